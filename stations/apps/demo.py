"""The whole loop on Station A (thesis §4.1): RAPID in, optimised RAPID out, and the proof.

1. signatures of every move operation (sigfit batch, v_tcp and AccSet acc swept, the
   ``simulated`` data set; each operation's signature is the lower envelope over the two,
   thesis L225, :mod:`sigfit.envelope`);
2. the station from the RAPID modules (:mod:`stations.rapid_io.build`), the unoptimised
   schedule under the controllers' first-come-first-served interlock
   (:mod:`stations.rapid_io.interlock`) and its makespan as the deadline (as in §4.1);
3. the ``mean`` optimum (BONMIN): durations d_i and zone orders;
4. robot code out (:mod:`stations.rapid_io.retime`): per operation the parameter that
   achieved its envelope near d_i, as speeddata or an AccSet around it, parsed and planned
   again (durations within 2 %, else the demo stops with a RetimeError naming the
   operation and writes no module);
5. the original and the optimised program of every robot run over one station cycle (the
   deadline) through the energy chain (``simulated``, ``torque_based``, ``measured``). The
   robot stands still where the schedule makes it wait (zone waits, the rest of the cycle):
   the run's program is the module with ``WaitTime`` inserted there, and each weld is a
   ``WaitTime`` of its station weld time (planned with ``weld_time_s = 0``);
6. the report (:mod:`stations.apps.demo_report`: Table 4.1 for the robot with most slack,
   and the station before and after).

Each stage is a private function that :func:`run_demo` calls in turn; the long ones (sweeps,
re-timing, runs) show a progress bar on stderr when it is a terminal. No matplotlib here
(plots: :mod:`stations.plots.demo`, imported only when plots are asked for).
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from tqdm import tqdm

from robots.assets import ASSETS_DIR
from robots.energy.record import DATASETS
from robots.energy.run import run_trajectory
from robots.energy.run_file import write_run_file
from robots.model.robot import Robot, cached_robot, load_robot
from robots.motion import plan_program
from robots.provenance import atomic_output, check_outputs, provenance
from robots.rapid import parse_module
from robots.rapid.program import AccSet, Program, WaitTime
from sigfit.batch import run_batch
from sigfit.operation import operations as sigfit_operations
from sigfit.pipeline import PipelineEvaluator
from stations.apps.demo_modes import mode_savings, physics_modes
from stations.apps.demo_peak import peak_cap_phase
from stations.apps.demo_report import DatasetFigures, DemoReport, InterlockCheck, build_report
from stations.errors import CommandLineError, StationsError
from stations.model.schedule import ScheduleEvaluation, evaluate_schedule
from stations.model.station import Station
from stations.optimize.front import deadline_slope_j_per_s
from stations.optimize.mean import solve_mean
from stations.optimize.result import OptimizationResult
from stations.rapid_io.build import (
    RapidStation,
    build_station,
    library_signatures,
    move_operation_ids,
    parse_robot_programs,
    plan_move_durations,
)
from stations.rapid_io.description import (
    RobotPlacement,
    StationDescription,
    load_station_description,
)
from stations.rapid_io.interlock import InterlockSchedule, first_come_first_served
from stations.rapid_io.retime import (
    DURATION_TOLERANCE,
    DurationCheck,
    RetimedOperation,
    RetimedProgram,
    RetimeError,
    retime_program,
)
from stations.rapid_io.segment import MOVE, WELD, RobotOperations

STATION_A = ASSETS_DIR / "stations" / "station_a"
POWER_GRID_S = 1e-3  # common grid of the station's summed power (the planner's sample period)

_T = TypeVar("_T")


@dataclass(frozen=True)
class DemoSettings:
    """What the demo runs.

    Attributes:
        station_dir: folder of RAPID modules with station.json.
        out_dir: where everything is written.
        robots: names of the robots to keep (None: all), for a reduced station.
        seed: master seed (signature sweeps and runs).
        n_points, span: signature sweep points and duration spread (sigfit.run_batch).
        parameters: the swept parameters (two or more: envelope signatures).
        workers: sweep worker processes (None: the CPU count).
        plots: write the PNGs.
    """

    station_dir: Path = STATION_A
    out_dir: Path = Path("esig-demo")
    robots: tuple[str, ...] | None = None
    seed: int = 0
    n_points: int = 6
    span: float = 2.0
    parameters: tuple[str, ...] = ("v_tcp", "acc")
    workers: int | None = None
    plots: bool = True


def _bar(items: Iterable[_T], total: int, desc: str) -> Iterator[_T]:
    """Progress over a long phase, on stderr; silent when stderr is not a terminal."""
    return iter(tqdm(items, total=total, desc=desc, file=sys.stderr, leave=False, disable=None))


def _timed_program(
    program: Program,
    rs_robot: RobotOperations,
    op_ids: Sequence[str],
    starts: Mapping[str, float],
    completions: Mapping[str, float],
    cycle_s: float,
) -> Program:
    """The program with the robot's standstills made explicit: WaitTime for each weld (its
    station time) and for each wait the schedule imposes, and a last one up to the cycle."""
    ops = rs_robot.operations
    wait_before: dict[int, float] = {}
    weld_after: dict[int, float] = {}
    prev_end = 0.0
    for op, op_id in zip(ops, op_ids, strict=True):
        gap = starts[op_id] - prev_end
        first = op.instruction_indices[0]
        if op.kind == MOVE and gap > 1e-9:
            wait_before[first] = wait_before.get(first, 0.0) + gap
        elif gap > 1e-9:
            # A process operation waits after the preceding move stopped: before its weld.
            weld_after[first] = weld_after.get(first, 0.0) + gap
        if op.kind == WELD:
            weld_after[first] = weld_after.get(first, 0.0) + op.fixed_duration_s
        prev_end = completions[op_id]
    # The operations index the original module; a written one may have AccSet lines more.
    at = _original_indices(rs_robot.program, program)
    out = []
    for k, ins in enumerate(program.instructions):
        if at.get(k) in wait_before:
            out.append(WaitTime(wait_before[at[k]], ins.source))
        out.append(ins)
        if at.get(k) in weld_after:
            out.append(WaitTime(weld_after[at[k]], ins.source))
    tail = cycle_s - prev_end
    if tail > 1e-9:
        out.append(WaitTime(tail, program.instructions[-1].source))
    return dataclasses.replace(program, instructions=tuple(out))


def _original_indices(original: Program, written: Program) -> dict[int, int]:
    """written instruction index -> original index, for a module the writer changed only by
    speed data and inserted ``AccSet`` lines (retime): the instructions match in order, and
    an inserted AccSet matches nothing."""
    out: dict[int, int] = {}
    i = 0
    for k, ins in enumerate(written.instructions):
        if i >= len(original.instructions):
            break
        ref = original.instructions[i]
        if type(ins) is not type(ref):
            continue  # an inserted AccSet
        if isinstance(ins, AccSet) and (ins.acc_percent, ins.ramp_percent) != (
            ref.acc_percent,
            ref.ramp_percent,
        ):
            continue
        out[k] = i
        i += 1
    if i != len(original.instructions):
        raise StationsError(
            f"{written.path}: the written module does not hold the original's "
            f"{len(original.instructions)} instructions in order (matched {i})"
        )
    return out


def _dataset_summary(rec: Any) -> dict[str, DatasetFigures]:
    out = {}
    for name in DATASETS:
        d = rec.datasets[name]
        idle = getattr(d, "energy_minus_idle_j", None)
        out[name] = DatasetFigures(
            energy_j=float(d.energy_j),
            peak_power_w=float(d.peak_power_w),
            mean_abs_jerk_m_s3=float(d.mean_abs_jerk_m_s3),
            duration_s=float(d.duration_s),
            energy_minus_idle_j=None if idle is None else float(idle),
        )
    return out


@dataclass(frozen=True)
class RunJob:
    """One cycle run of one robot program (picklable, for a worker process)."""

    robot: str
    phase: str
    model: str
    tool: str | None
    program: Program
    seed: int
    out_path: str


@dataclass(frozen=True)
class RunSummary:
    """What the report and the plots need of a run (the full record is in ``out_path``).

    Attributes:
        datasets: per data set, the run's energy, peak power, jerk and duration.
        power: per data set, (t [s], power [W]) on a 1 kHz grid (for station sums and plots).
        tcp: (t [s], |v| [m/s], |a| [m/s²], |j| [m/s³]) of the TCP, planner samples.
        instruction_starts_s: planned (start, duration) of every instruction by index [s].
        move_indices: indices of the run program's moves (to map back to the module's).
    """

    robot: str
    phase: str
    datasets: dict[str, DatasetFigures]
    power: dict[str, tuple[np.ndarray, np.ndarray]]
    tcp: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    instruction_starts_s: dict[int, tuple[float, float]]
    move_indices: tuple[int, ...] = ()


def _run_job(job: RunJob) -> RunSummary:
    robot = cached_robot(job.model, job.tool)
    traj = plan_program(job.program, robot, weld_time_s=0.0)
    rec = run_trajectory(traj, robot, seed=job.seed, datasets=DATASETS)
    write_run_file(rec, job.out_path, command="esig demo", phase=job.phase)
    grid = np.arange(0.0, traj.duration_s, POWER_GRID_S)
    power = {}
    for name in DATASETS:
        tr = power_trace(rec, name)
        if tr is not None:
            power[name] = (grid, np.interp(grid, tr[0] - tr[0][0], tr[1]))
    tcp = (
        np.asarray(traj.t),
        np.linalg.norm(traj.tcp_velocity, axis=1),
        np.linalg.norm(traj.tcp_acceleration, axis=1),
        np.linalg.norm(traj.tcp_jerk, axis=1),
    )
    starts = {p.index: (p.start_s, p.duration_s) for p in traj.instructions}
    return RunSummary(
        job.robot, job.phase, _dataset_summary(rec), power, tcp, starts, job.program.move_indices
    )


@dataclass(frozen=True)
class RetimeJob:
    """Robot code out for one robot (picklable, for a worker process)."""

    robot: str
    model: str
    tool: str | None
    program: Program
    durations_s: dict[str, float]
    signatures: dict[str, Any]


def _retime_job(job: RetimeJob) -> RetimedProgram:
    ev = PipelineEvaluator(job.model, job.tool, datasets=("simulated",))
    ops = sigfit_operations(job.program)
    stretched = [
        o
        for o in ops
        if o.operation_id in job.signatures
        and job.durations_s.get(o.operation_id, 0.0)
        > job.signatures[o.operation_id].d_min_s * (1.0 + 1e-4)
    ]
    ctx = (
        dict(zip((o.operation_id for o in ops), ev.prepare(job.program, ops), strict=True))
        if stretched
        else {}
    )

    def plan(op, parameter, value):
        return ev.plan(op, ctx[op.operation_id], parameter, value).duration_s

    return retime_program(job.robot, job.program, job.durations_s, job.signatures, plan)


def move_durations_from_run(robot_ops: RobotOperations, summary: RunSummary) -> dict[str, float]:
    """Each move operation's duration in a run of the (timed) program [s]: from the start of
    its first move to the end of its last (both stop points)."""
    run_of = dict(zip(robot_ops.program.move_indices, summary.move_indices, strict=True))
    times = summary.instruction_starts_s
    out = {}
    for op, op_id in zip(robot_ops.moves(), move_operation_ids(robot_ops), strict=True):
        t0 = times[run_of[op.instruction_indices[0]]][0]
        s_last, d_last = times[run_of[op.instruction_indices[-1]]]
        out[op_id] = s_last + d_last - t0
    return out


def power_trace(rec: Any, dataset: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(t [s], power [W]) of one data set of a run, as its energy and peak count it: the
    DC-side power after the run's clip rule (simulated, torque_based) or the analyser's AC
    power (measured) (:meth:`robots.energy.record.RunRecord.dataset_power_w`)."""
    return rec.dataset_power_w(dataset)


@dataclass(frozen=True)
class _Context:
    """What every stage reads: the settings, the station's RAPID and the robot models."""

    settings: DemoSettings
    out: Path
    description: StationDescription
    robots_ops: tuple[RobotOperations, ...]
    placements: dict[str, RobotPlacement]
    models: dict[str, Robot]
    progress: Callable[[str], None]


def _load(settings: DemoSettings, progress: Callable[[str], None]) -> _Context:
    """The output folders, the station description (reduced to ``settings.robots``), every
    robot's module cut into operations, and the robot models."""
    out = Path(settings.out_dir)
    check_outputs([], [settings.station_dir], folders=[("-o", out)])
    description = load_station_description(settings.station_dir)
    if settings.robots:
        known = [p.name for p in description.robots]
        unknown = [r for r in settings.robots if r not in known]
        if unknown:
            raise CommandLineError(
                f"--robots {' '.join(unknown)}: not in {settings.station_dir} "
                f"(robots: {', '.join(known)})"
            )
        keep = [p for p in description.robots if p.name in settings.robots]
        description = dataclasses.replace(description, robots=tuple(keep))
    # only now that the arguments are known good: nothing is left behind by a bad one
    (out / "modules").mkdir(parents=True, exist_ok=True)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    models = {
        p.name: (load_robot(p.model) if p.tool is None else load_robot(p.model, tool=p.tool))
        for p in description.robots
    }
    return _Context(
        settings=settings,
        out=out,
        description=description,
        robots_ops=parse_robot_programs(description),
        placements={p.name: p for p in description.robots},
        models=models,
        progress=progress,
    )


def _signatures(ctx: _Context) -> dict[str, Any]:
    """Stage 1: a signature of every move operation (the envelope over the swept parameters),
    one sweep batch per robot model."""
    settings = ctx.settings
    ctx.progress(
        f"[1/6] signatures: sweeping {sum(len(r.moves()) for r in ctx.robots_ops)} move "
        f"operations of {len(ctx.robots_ops)} robots over {', '.join(settings.parameters)} "
        f"({settings.n_points} points each)"
    )
    by_model: dict[tuple[str, str | None], list[Program]] = {}
    for r in ctx.robots_ops:
        p = ctx.placements[r.robot]
        by_model.setdefault((p.model, p.tool), []).append(r.program)
    signatures: dict[str, Any] = {}
    for (model, tool), programs in by_model.items():
        res = run_batch(
            programs,
            PipelineEvaluator(model, tool, datasets=("simulated",)),
            ctx.out / "library.h5",
            parameters=settings.parameters,
            n_points=settings.n_points,
            span=settings.span,
            seed=settings.seed,
            dataset="simulated",
            workers=settings.workers,
            progress=sys.stderr if sys.stderr.isatty() else None,  # the sweeps' own bar
        )
        for w in res.warnings:
            ctx.progress(f"      {w}")
        signatures.update(library_signatures(res.library, ctx.robots_ops, ctx.description))
    return signatures


def _station(
    ctx: _Context, signatures: Mapping[str, Any]
) -> tuple[RapidStation, InterlockSchedule]:
    """Stage 2: the station and its unoptimised schedule under the controllers' interlock;
    that schedule's makespan becomes the deadline."""
    missing = [r for r in ctx.robots_ops if any(i not in signatures for i in move_operation_ids(r))]
    durations0 = plan_move_durations(missing, ctx.description) if missing else {}
    rs = build_station(
        ctx.robots_ops,
        name=ctx.description.name,
        deadline_s=1.0,  # replaced below by the unoptimised makespan
        move_durations_s=durations0,
        signatures=signatures,
        description=ctx.description,
    )
    before = first_come_first_served(rs.station)
    station = rs.station.with_deadline(before.makespan_s)
    ctx.progress(
        f"[2/6] station {station.name}: {len(station.operations)} operations, "
        f"{len(station.zones)} zones; unoptimised makespan {before.makespan_s:.3f} s = deadline"
    )
    return dataclasses.replace(rs, station=station), before


def _write_programs(
    ctx: _Context,
    pmap: Callable[..., Iterator[Any]],
    station: Station,
    result: OptimizationResult,
    signatures: Mapping[str, Any],
) -> tuple[
    dict[str, Program],
    dict[str, tuple[RetimedOperation, ...]],
    ScheduleEvaluation,
    InterlockSchedule,
]:
    """Stage 4: speed data for the optimised durations, one module written per robot, parsed
    again; the written programs' schedule at their planned durations, with the optimiser's
    zone orders and under the controllers' interlock.

    Returns:
        (robot -> written program, robot -> its re-timed operations, the schedule with the
        optimiser's zone orders, the interlock's schedule).
    """
    jobs = []
    for r in ctx.robots_ops:
        p = ctx.placements[r.robot]
        ids = set(move_operation_ids(r))
        jobs.append(
            RetimeJob(
                r.robot,
                p.model,
                p.tool,
                r.program,
                {k: v for k, v in result.durations_s.items() if k in ids},
                {k: v for k, v in signatures.items() if k in ids},
            )
        )
    written: dict[str, Program] = {}
    retimed: dict[str, tuple[RetimedOperation, ...]] = {}
    after_durations = dict(result.durations_s)
    # Every robot's refinement first: a RetimeError (an operation no setting brings within
    # 2 % of d_i) stops the demo before any module is written.
    retimed_programs = list(_bar(pmap(_retime_job, jobs), len(jobs), "robot code out"))
    for r, rp in zip(ctx.robots_ops, retimed_programs, strict=True):
        path = ctx.out / "modules" / Path(ctx.placements[r.robot].module).name
        written[r.robot] = parse_module(
            rp.text, str(path), vmax_m_s=ctx.models[r.robot].max_tcp_speed_m_s
        )
        retimed[r.robot] = rp.operations
        changed = {o.operation_id for o in rp.operations}
        for o in rp.operations:
            after_durations[o.operation_id] = o.planned_duration_s
        for op_id in move_operation_ids(r):  # unchanged: programmed (fastest) duration
            if op_id not in changed:
                after_durations[op_id] = station.operations[station.index(op_id)].d_min_s
    after = evaluate_schedule(station, after_durations, result.zone_orders, deadline_s=None)
    return written, retimed, after, first_come_first_served(station, after_durations)


def _run_cycles(
    ctx: _Context,
    pmap: Callable[..., Iterator[Any]],
    rs: RapidStation,
    schedules: Mapping[str, tuple[Mapping[str, Program], Any]],
    cycle_s: float,
) -> dict[str, dict[str, RunSummary]]:
    """Stage 5: every robot's program of each phase run over one cycle through the energy
    chain, standing still where that phase's schedule makes it wait.

    Args:
        schedules: phase -> (robot -> program, schedule with ``starts_s``/``completions_s``).

    Returns:
        phase -> robot -> run summary.
    """
    jobs = []
    for r in ctx.robots_ops:
        p = ctx.placements[r.robot]
        for phase, (programs, schedule) in schedules.items():
            timed = _timed_program(
                programs[r.robot],
                r,
                rs.operation_ids[r.robot],
                schedule.starts_s,
                schedule.completions_s,
                cycle_s,
            )
            jobs.append(
                RunJob(
                    r.robot,
                    phase,
                    p.model,
                    p.tool,
                    timed,
                    ctx.settings.seed,
                    str(ctx.out / "runs" / f"{r.robot}_{phase}.h5"),
                )
            )
    runs: dict[str, dict[str, RunSummary]] = {phase: {} for phase in schedules}
    for summary in _bar(pmap(_run_job, jobs), len(jobs), "cycle runs"):
        runs[summary.phase][summary.robot] = summary
        ctx.progress(
            f"      ran {summary.robot} {summary.phase}: simulated "
            f"{summary.datasets['simulated'].energy_j / 1e3:.2f} kJ"
        )
    ctx.progress(f"[5/6] runs of {len(jobs)} programs over the {cycle_s:.2f} s cycle done")
    return runs


def _run_capped(ctx, pmap, rs: RapidStation, capped, signatures, cycle_s) -> list[RunSummary]:
    """A peak-capped optimum as robot code, run over one cycle (:mod:`stations.apps.demo_peak`)."""
    written, _, schedule, _ = _write_programs(ctx, pmap, rs.station, capped, signatures)
    return list(
        _run_cycles(ctx, pmap, rs, {"capped": (written, schedule)}, cycle_s)["capped"].values()
    )


def _duration_checks(
    ctx: _Context, runs: Mapping[str, RunSummary], result: OptimizationResult
) -> list[DurationCheck]:
    """Every optimised move operation's duration in the run of its written module, against
    the optimiser's d_i."""
    checks = [
        DurationCheck(op_id, result.durations_s[op_id], d)
        for r in ctx.robots_ops
        for op_id, d in move_durations_from_run(r, runs[r.robot]).items()
    ]
    worst = max(checks, key=lambda c: c.relative_error)
    if worst.relative_error > DURATION_TOLERANCE:
        raise RetimeError(
            f"the written module of {worst.operation_id} plans to "
            f"{worst.planned_duration_s:.4f} s in the cycle run against d_i = "
            f"{worst.target_duration_s:.4f} s ({100 * worst.relative_error:.2f} % > "
            f"{100 * DURATION_TOLERANCE:g} %); no module written"
        )
    ctx.progress(
        f"      the written modules, planned again, give the optimised durations within "
        f"{100 * worst.relative_error:.2f} % (limit {100 * DURATION_TOLERANCE:g} %)"
    )
    return checks


def _save_modules(written: Mapping[str, Program]) -> None:
    """The optimised modules, once they are known to re-plan to d_i (atomic writes)."""
    for program in written.values():
        with atomic_output(Path(program.path)) as tmp:
            tmp.write_text(program.text)


def run_demo(settings: DemoSettings, progress: Callable[[str], None] = print) -> DemoReport:
    """Run the loop; write modules, library, runs, report.json (and plots) to ``out_dir``."""
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    ctx = _load(settings, progress)
    signatures = _signatures(ctx)
    timings["signatures_s"] = time.perf_counter() - t0

    rs, before = _station(ctx, signatures)
    station, deadline = rs.station, before.makespan_s

    # 3. the optimum (BONMIN)
    t1 = time.perf_counter()
    result = solve_mean(station, deadline)
    slope = deadline_slope_j_per_s(station, result)  # what one more second of cycle buys
    result = dataclasses.replace(
        result, details={**result.details, "deadline_slope_j_per_s": slope}
    )
    timings["optimize_s"] = time.perf_counter() - t1
    progress(
        f"[3/6] mean optimum: {result.status}, predicted energy {result.objective:.1f} J "
        f"(at d_min {station.energy_j({}):.1f} J), makespan {result.makespan_s:.3f} s"
    )

    # 4.-5. Both stages use one worker per program at most; the pool serves them both.
    workers = max(1, min(2 * len(ctx.robots_ops), settings.workers or os.cpu_count() or 1))
    pool = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
    pmap = pool.map if pool is not None else map
    try:
        t1 = time.perf_counter()
        written, retimed, after_eval, after_fcfs = _write_programs(
            ctx, pmap, station, result, signatures
        )
        timings["write_s"] = time.perf_counter() - t1
        progress(
            f"[4/6] optimised RAPID in {ctx.out / 'modules'}: "
            f"{sum(len(v) for v in retimed.values())} operations slowed; "
            f"planned makespan {after_eval.earliest_makespan_s:.3f} s (interlock: "
            f"{after_fcfs.makespan_s:.3f} s)"
        )
        t1 = time.perf_counter()
        originals = {r.robot: r.program for r in ctx.robots_ops}
        runs = _run_cycles(
            ctx,
            pmap,
            rs,
            {"before": (originals, before), "after": (written, after_eval)},
            deadline,
        )
        timings["runs_s"] = time.perf_counter() - t1
        peak_cap = peak_cap_phase(
            station,
            deadline,
            result,
            list(runs["before"].values()),
            list(runs["after"].values()),
            lambda capped: _run_capped(ctx, pmap, rs, capped, signatures, deadline),
            progress,
        )
    finally:
        if pool is not None:
            pool.shutdown()
    checks = _duration_checks(ctx, runs["after"], result)
    _save_modules(written)
    savings = mode_savings(  # the waits of the optimised cycle in the cheapest fitting mode
        station, after_eval.starts_s, after_eval.completions_s, deadline, physics_modes(ctx.models)
    )

    # 6. the report
    timings["total_s"] = time.perf_counter() - t0
    report = build_report(
        rs,
        before,
        after_eval,
        runs,
        deadline,
        checks,
        retimed,
        result,
        InterlockCheck.of(after_fcfs, result),
        power_modes=savings,
        peak_cap=peak_cap,
        timings_s=timings,
        provenance=provenance(
            model_hash=next(iter(ctx.models.values())).model_hash,
            seed=settings.seed,
            station=str(settings.station_dir),
            command="esig demo",
        ),
    )
    with atomic_output(ctx.out / "report.json") as tmp:
        tmp.write_text(json.dumps(report.to_json_dict(), indent=2))
    if settings.plots:
        from stations.plots.demo import write_demo_plots  # matplotlib only when asked for

        pngs = write_demo_plots(ctx.out, rs, before, result, after_eval, runs, deadline)
        report = dataclasses.replace(report, plots=tuple(str(p) for p in pngs))
    progress("[6/6] report written: " + str(ctx.out / "report.json"))
    return report


__all__ = [
    "DURATION_TOLERANCE",
    "STATION_A",
    "DemoSettings",
    "RetimeJob",
    "RunJob",
    "RunSummary",
    "move_durations_from_run",
    "power_trace",
    "run_demo",
]
