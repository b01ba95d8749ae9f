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

Stages 4 and 5 are :mod:`stations.rapid_io.replay` (shared with ``esig optimize DIR
--peak-cap``, which re-simulates its capped result the same way); the peak cap's phase is
:mod:`stations.apps.demo_peak`. Each stage is a function that :func:`run_demo` calls in turn;
the long ones (sweeps, re-timing, runs) show a progress bar on stderr when it is a terminal. No
matplotlib here (plots: :mod:`stations.plots.demo`, imported only when plots are asked for).
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import time
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robots.assets import ASSETS_DIR
from robots.model.robot import Robot, load_robot
from robots.provenance import atomic_output, check_outputs, provenance
from robots.rapid.program import Program
from sigfit.batch import run_batch
from sigfit.pipeline import PipelineEvaluator
from stations.apps.demo_modes import mode_savings, physics_modes
from stations.apps.demo_peak import peak_cap_phase
from stations.apps.demo_report import DemoReport, InterlockCheck, build_report
from stations.errors import CommandLineError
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
from stations.rapid_io.peak_check import resimulate_peak
from stations.rapid_io.peak_cuts import solve_peak_by_resimulation
from stations.rapid_io.replay import (
    CycleSetup,
    RunSummary,
    move_durations_from_run,
    run_cycles,
    save_modules,
    write_programs,
)
from stations.rapid_io.retime import DURATION_TOLERANCE, DurationCheck, RetimeError
from stations.rapid_io.segment import RobotOperations

STATION_A = ASSETS_DIR / "stations" / "station_a"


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


def _signatures(ctx: _Context) -> tuple[dict[str, Any], dict[str, Any]]:
    """Stage 1: a signature of every move operation (the envelope over the swept parameters),
    one sweep batch per robot model; and every operation's start configuration, by id
    (:attr:`sigfit.batch.BatchResult.contexts`)."""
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
    contexts: dict[str, Any] = {}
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
        contexts.update(res.contexts)
    return signatures, contexts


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


def _run_capped(
    setup: CycleSetup,
    capped: OptimizationResult,
    signatures: Mapping[str, Any],
    contexts: Mapping[str, Any],
    cycle_s: float,
    pmap: Callable[..., Any],
    progress: Callable[[str], None],
) -> list[RunSummary]:
    """A peak-capped optimum as robot code, run over one cycle (:mod:`stations.apps.demo_peak`),
    at the result's own start times: they keep moves of different robots apart where the cap
    needs it, which the earliest-start schedule of the same durations would not."""
    written = write_programs(
        setup, capped, signatures, pmap=pmap, release_s=capped.starts_s, contexts=contexts
    )
    phases = {"capped": (written.programs, written.schedule)}
    runs = run_cycles(setup, phases, cycle_s, pmap=pmap, progress=progress)["capped"]
    progress(f"[5/6] runs of {len(runs)} programs over the {cycle_s:.2f} s cycle done")
    return list(runs.values())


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


def run_demo(settings: DemoSettings, progress: Callable[[str], None] = print) -> DemoReport:
    """Run the loop; write modules, library, runs, report.json (and plots) to ``out_dir``."""
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    ctx = _load(settings, progress)
    # the operations' start configurations, as the batch prepared them: the writer's
    # refinement plans the same operations on the same robots from there
    signatures, contexts = _signatures(ctx)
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
    setup = CycleSetup(
        rs,
        {n: m.max_tcp_speed_m_s for n, m in ctx.models.items()},
        ctx.out / "modules",
        ctx.out / "runs",
        settings.seed,
    )
    workers = max(1, min(2 * len(ctx.robots_ops), settings.workers or os.cpu_count() or 1))
    pool = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
    pmap = pool.map if pool is not None else map
    try:
        t1 = time.perf_counter()
        written = write_programs(setup, result, signatures, pmap=pmap, contexts=contexts)
        after_eval = written.schedule
        timings["write_s"] = time.perf_counter() - t1
        progress(
            f"[4/6] optimised RAPID in {ctx.out / 'modules'}: "
            f"{sum(len(v) for v in written.retimed.values())} operations slowed; "
            f"planned makespan {after_eval.earliest_makespan_s:.3f} s (interlock: "
            f"{written.interlock.makespan_s:.3f} s)"
        )
        t1 = time.perf_counter()
        originals = {r.robot: r.program for r in ctx.robots_ops}
        phases = {"before": (originals, before), "after": (written.programs, after_eval)}
        runs = run_cycles(setup, phases, deadline, pmap=pmap, progress=progress)
        progress(
            f"[5/6] runs of {2 * len(rs.robots)} programs over the {deadline:.2f} s cycle done"
        )
        timings["runs_s"] = time.perf_counter() - t1
        peak_cap = peak_cap_phase(
            station,
            deadline,
            result,
            list(runs["before"].values()),
            list(runs["after"].values()),
            lambda capped: _run_capped(
                setup, capped, signatures, contexts, deadline, pmap, progress
            ),
            progress,
            cut_loop=lambda cap: solve_peak_by_resimulation(
                rs,
                cap,
                deadline,
                uncapped=result,
                oracle=lambda rapid, res, c: resimulate_peak(rapid, res, cap_w=c, pmap=pmap),
            ),
        )
    finally:
        if pool is not None:
            pool.shutdown()
    checks = _duration_checks(ctx, runs["after"], result)
    save_modules(written.programs)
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
        written.retimed,
        result,
        InterlockCheck.of(written.interlock, result),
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
    "run_demo",
]
