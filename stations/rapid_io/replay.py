"""A station's schedule replayed as robot code: modules written for its durations, one cycle of
every robot run through the energy chain, and the robots' power summed over the cycle.

The stages, each a function of a :class:`CycleSetup` (the station's RAPID and where files go):

1. :func:`write_programs`: speed data for an optimiser's durations d_i
   (:func:`stations.rapid_io.retime.retime_program`, one job per robot), each robot's module
   parsed again (nothing is written to disk here: :func:`save_modules` does that, once the
   caller has checked the result); the written programs' schedule at their planned durations,
   with the result's zone orders.
2. :func:`run_cycles`: every robot's program of each phase made a cycle program
   (:func:`timed_program`: a ``WaitTime`` for each weld and for every wait the schedule
   imposes, and one up to the cycle's end) and run through the energy chain
   (:func:`robots.energy.run.run_trajectory`).
3. :func:`station_power_w` / :func:`station_peak_w`: the robots' power summed.

**The common time grid.** Every cycle program starts at t = 0 of the station's cycle and stands
still wherever its schedule has it wait, so the robot's run is on the station's clock: its power
is resampled on the grid t_k = k·:data:`POWER_GRID_S` from 0, and the station's power at t_k is
the sum of the robots' samples at t_k (the schedule's start offsets are in the programs' waits).

The schedule of the written programs is the earliest-start one for their planned durations, or,
with ``release_s`` (a peak-capped result: its start times keep moves of different robots apart),
each operation no earlier than its start in the result. The planned durations are within 2 % of
d_i and not above it by more than a planner sample (:mod:`stations.rapid_io.retime`), so that
schedule keeps the result's separations and its makespan.

Used by ``esig demo`` (:mod:`stations.apps.demo`) and by ``esig optimize DIR --peak-cap``
(:mod:`stations.commands.optimize`), which re-simulates every capped result this way.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from tqdm import tqdm

from robots.energy.record import DATASETS
from robots.energy.run import run_trajectory
from robots.energy.run_file import write_run_file
from robots.model.robot import cached_robot
from robots.motion import plan_program
from robots.provenance import atomic_output
from robots.rapid import parse_module
from robots.rapid.program import AccSet, Program, WaitTime
from sigfit.operation import operations as sigfit_operations
from sigfit.pipeline import PipelineEvaluator
from stations.errors import StationsError
from stations.model.graph import predecessor_lists, topological_order
from stations.model.schedule import ScheduleEvaluation, evaluate_schedule
from stations.model.station import Station
from stations.optimize.result import OptimizationResult
from stations.rapid_io.build import RapidStation, move_operation_ids
from stations.rapid_io.description import RobotPlacement
from stations.rapid_io.interlock import InterlockSchedule, first_come_first_served
from stations.rapid_io.retime import RetimedOperation, RetimedProgram, retime_program
from stations.rapid_io.segment import MOVE, WELD, RobotOperations

POWER_GRID_S = 1e-3  # common grid of the station's summed power (the planner's sample period)

_T = TypeVar("_T")
Pmap = Callable[..., Iterator[Any]]


def progress_bar(items: Iterable[_T], total: int, desc: str) -> Iterator[_T]:
    """Progress over a long phase, on stderr; silent when stderr is not a terminal."""
    return iter(tqdm(items, total=total, desc=desc, file=sys.stderr, leave=False, disable=None))


@dataclass(frozen=True)
class CycleSetup:
    """What every stage reads: the station's RAPID, where files go, the runs' seed.

    Attributes:
        rapid: the station and the RAPID it was built from (robots, description, ids).
        max_tcp_speed_m_s: robot -> its model's TCP speed limit (parses ``vmax``) [m/s].
        modules_dir: the folder a written module is named in (written only by
            :func:`save_modules`).
        runs_dir: where each run's file is written (None: no run files).
        seed: the runs' seed (the measured data set's noise).
        datasets: the data sets run (the first is the one a caller sums, e.g. p̂'s).
        command: recorded in the run files' provenance.
    """

    rapid: RapidStation
    max_tcp_speed_m_s: Mapping[str, float]
    modules_dir: Path
    runs_dir: Path | None
    seed: int
    datasets: tuple[str, ...] = DATASETS
    command: str = "esig demo"

    @property
    def placements(self) -> dict[str, RobotPlacement]:
        if self.rapid.description is None:
            raise StationsError(f"station {self.rapid.station.name}: no station description")
        return {p.name: p for p in self.rapid.description.robots}


@dataclass(frozen=True)
class DatasetFigures:
    """One data set of one run (a robot) or of the station over one cycle.

    Attributes:
        energy_j: energy over the cycle [J].
        peak_power_w: peak power [W]; None when a station sum cannot be formed.
        mean_abs_jerk_m_s3: mean |TCP jerk| [m/s³] (station: mean of the robots').
        duration_s: length of the run [s] (robots only).
        energy_minus_idle_j: energy less the idle power's (measured data set only) [J].
    """

    energy_j: float
    peak_power_w: float | None
    mean_abs_jerk_m_s3: float
    duration_s: float | None = None
    energy_minus_idle_j: float | None = None

    def to_json_dict(self) -> dict[str, float | None]:
        out: dict[str, float | None] = {
            "energy_j": self.energy_j,
            "peak_power_w": self.peak_power_w,
            "mean_abs_jerk_m_s3": self.mean_abs_jerk_m_s3,
        }
        if self.duration_s is not None:
            out["duration_s"] = self.duration_s
        if self.energy_minus_idle_j is not None:
            out["energy_minus_idle_j"] = self.energy_minus_idle_j
        return out


# ---------------------------------------------------------------------------------------------
# Cycle programs: the schedule's standstills made explicit
# ---------------------------------------------------------------------------------------------


def timed_program(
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


# ---------------------------------------------------------------------------------------------
# One cycle run of one robot
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunJob:
    """One cycle run of one robot program (picklable, for a worker process).

    Attributes:
        out_path: the run file, or None (not written).
        datasets: the data sets run.
    """

    robot: str
    phase: str
    model: str
    tool: str | None
    program: Program
    seed: int
    out_path: str | None
    datasets: tuple[str, ...] = DATASETS
    command: str = "esig demo"


@dataclass(frozen=True)
class RunSummary:
    """What a report and the plots need of a run (the full record is in the run file).

    Attributes:
        datasets: per data set, the run's energy, peak power, jerk and duration.
        power: per data set, (t [s], power [W]) on the :data:`POWER_GRID_S` grid from 0.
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


def power_trace(rec: Any, dataset: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(t [s], power [W]) of one data set of a run, as its energy and peak count it: the
    DC-side power after the run's clip rule (simulated, torque_based) or the analyser's AC
    power (measured) (:meth:`robots.energy.record.RunRecord.dataset_power_w`)."""
    return rec.dataset_power_w(dataset)


def _dataset_summary(rec: Any, datasets: Sequence[str]) -> dict[str, DatasetFigures]:
    out = {}
    for name in datasets:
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


def run_job(job: RunJob) -> RunSummary:
    """Plan the cycle program (weld time 0: the welds are its WaitTimes) and run it."""
    robot = cached_robot(job.model, job.tool)
    traj = plan_program(job.program, robot, weld_time_s=0.0)
    rec = run_trajectory(traj, robot, seed=job.seed, datasets=job.datasets)
    if job.out_path is not None:
        write_run_file(rec, job.out_path, command=job.command, phase=job.phase)
    grid = np.arange(0.0, traj.duration_s, POWER_GRID_S)
    power = {}
    for name in job.datasets:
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
        job.robot,
        job.phase,
        _dataset_summary(rec, job.datasets),
        power,
        tcp,
        starts,
        job.program.move_indices,
    )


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


# ---------------------------------------------------------------------------------------------
# Robot code out
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RetimeJob:
    """Robot code out for one robot (picklable, for a worker process)."""

    robot: str
    model: str
    tool: str | None
    program: Program
    durations_s: dict[str, float]
    signatures: dict[str, Any]
    contexts: dict[str, Any] | None = None


def retime_job(job: RetimeJob) -> RetimedProgram:
    """The robot's module re-timed, each stretched operation refined by re-planning it, from
    the start configurations ``job.contexts`` gives (every operation's, as the signature
    batch prepared them on the same evaluator: :attr:`sigfit.batch.BatchResult.contexts`), or
    else prepared here (each operation planned once at the program's settings)."""
    ev = PipelineEvaluator(job.model, job.tool, datasets=("simulated",))
    ops = sigfit_operations(job.program)
    stretched = [
        o
        for o in ops
        if o.operation_id in job.signatures
        and job.durations_s.get(o.operation_id, 0.0)
        > job.signatures[o.operation_id].d_min_s * (1.0 + 1e-4)
    ]
    given = job.contexts or {}
    if not stretched:
        ctx = {}
    elif all(o.operation_id in given for o in ops):
        ctx = given
    else:
        ctx = dict(zip((o.operation_id for o in ops), ev.prepare(job.program, ops), strict=True))

    def plan(op, parameter, value):
        return ev.planned_duration_s(op, ctx[op.operation_id], parameter, value)

    return retime_program(job.robot, job.program, job.durations_s, job.signatures, plan)


@dataclass(frozen=True)
class WrittenPrograms:
    """Robot code for a result, parsed again (not yet saved).

    Attributes:
        programs: robot -> its written program (``path`` in ``modules_dir``).
        retimed: robot -> its operations whose speed data changed.
        schedule: the written programs' schedule at their planned durations (module docstring).
        interlock: the controllers' first-come-first-served schedule of them.
    """

    programs: dict[str, Program]
    retimed: dict[str, tuple[RetimedOperation, ...]]
    schedule: ScheduleEvaluation
    interlock: InterlockSchedule


def write_programs(
    setup: CycleSetup,
    result: OptimizationResult,
    signatures: Mapping[str, Any] | None = None,
    *,
    pmap: Pmap = map,
    release_s: Mapping[str, float] | None = None,
    contexts: Mapping[str, Any] | None = None,
) -> WrittenPrograms:
    """Speed data for the result's durations, one module per robot, parsed again, and the
    written programs' schedule.

    Args:
        signatures: by move operation id, sigfit signatures (None: ``setup.rapid.signatures``).
        pmap: a map over jobs (a process pool's, or the builtin).
        release_s: no operation starts before this [s] (a capped result's ``starts_s``);
            None: earliest starts.
        contexts: by move operation id, the start configurations the signature batch
            prepared for these very programs on the same robot models
            (:attr:`sigfit.batch.BatchResult.contexts`); None, or a robot without all of its
            operations there: each robot's program is planned once to find them.

    Raises:
        RetimeError: an operation no setting brings within 2 % of d_i (before any module is
            parsed: the caller writes nothing).
    """
    station = setup.rapid.station
    signatures = setup.rapid.signatures if signatures is None else signatures
    placements = setup.placements
    jobs = []
    for r in setup.rapid.robots:
        p = placements[r.robot]
        ids = set(move_operation_ids(r))
        jobs.append(
            RetimeJob(
                r.robot,
                p.model,
                p.tool,
                r.program,
                {k: v for k, v in result.durations_s.items() if k in ids},
                {k: v for k, v in signatures.items() if k in ids},
                None if contexts is None else dict(contexts),
            )
        )
    written: dict[str, Program] = {}
    retimed: dict[str, tuple[RetimedOperation, ...]] = {}
    durations = dict(result.durations_s)
    # Every robot's refinement first: a RetimeError (an operation no setting brings within
    # 2 % of d_i) stops before any module is parsed.
    retimed_programs = list(progress_bar(pmap(retime_job, jobs), len(jobs), "robot code out"))
    for r, rp in zip(setup.rapid.robots, retimed_programs, strict=True):
        path = setup.modules_dir / Path(placements[r.robot].module).name
        written[r.robot] = parse_module(
            rp.text, str(path), vmax_m_s=setup.max_tcp_speed_m_s[r.robot]
        )
        retimed[r.robot] = rp.operations
        changed = {o.operation_id for o in rp.operations}
        for o in rp.operations:
            durations[o.operation_id] = o.planned_duration_s
        for op_id in move_operation_ids(r):  # unchanged: programmed (fastest) duration
            if op_id not in changed:
                durations[op_id] = station.operations[station.index(op_id)].d_min_s
    starts = None if release_s is None else released_starts(station, durations, result, release_s)
    schedule = evaluate_schedule(station, durations, result.zone_orders, starts, deadline_s=None)
    return WrittenPrograms(written, retimed, schedule, first_come_first_served(station, durations))


def released_starts(
    station: Station,
    durations_s: Mapping[str, float],
    result: OptimizationResult,
    release_s: Mapping[str, float],
) -> dict[str, float]:
    """S_v = max(release_v, max over predecessors u of C_u): the earliest starts with release
    times, over the station's arcs and the result's zone orders [s]."""
    n = len(station.operations)
    arcs = station.base_arcs + station.zone_arcs(result.zone_orders)
    preds = predecessor_lists(n, arcs)
    d = station.deterministic_durations_s(durations_s) + np.array(
        [op.mean_extra_s for op in station.operations]
    )
    s = np.zeros(n)
    for v in topological_order(n, arcs):
        s[v] = max(
            [float(release_s.get(station.operation_ids[v], 0.0))] + [s[u] + d[u] for u in preds[v]]
        )
    return dict(zip(station.operation_ids, map(float, s), strict=True))


def save_modules(written: Mapping[str, Program]) -> None:
    """The written modules, at their programs' paths (atomic writes)."""
    for program in written.values():
        with atomic_output(Path(program.path)) as tmp:
            tmp.write_text(program.text)


# ---------------------------------------------------------------------------------------------
# Cycle runs and the station's power
# ---------------------------------------------------------------------------------------------


def run_cycles(
    setup: CycleSetup,
    schedules: Mapping[str, tuple[Mapping[str, Program], Any]],
    cycle_s: float,
    *,
    pmap: Pmap = map,
    progress: Callable[[str], None] | None = None,
) -> dict[str, dict[str, RunSummary]]:
    """Every robot's program of each phase run over one cycle through the energy chain,
    standing still where that phase's schedule makes it wait.

    Args:
        schedules: phase -> (robot -> program, schedule with ``starts_s``/``completions_s``).
        cycle_s: the cycle's length [s] (every program waits up to it).

    Returns:
        phase -> robot -> run summary.
    """
    placements = setup.placements
    jobs = []
    for r in setup.rapid.robots:
        p = placements[r.robot]
        for phase, (programs, schedule) in schedules.items():
            timed = timed_program(
                programs[r.robot],
                r,
                setup.rapid.operation_ids[r.robot],
                schedule.starts_s,
                schedule.completions_s,
                cycle_s,
            )
            out = None if setup.runs_dir is None else str(setup.runs_dir / f"{r.robot}_{phase}.h5")
            jobs.append(
                RunJob(
                    r.robot,
                    phase,
                    p.model,
                    p.tool,
                    timed,
                    setup.seed,
                    out,
                    setup.datasets,
                    setup.command,
                )
            )
    runs: dict[str, dict[str, RunSummary]] = {phase: {} for phase in schedules}
    for summary in progress_bar(pmap(run_job, jobs), len(jobs), "cycle runs"):
        runs[summary.phase][summary.robot] = summary
        if progress is not None:
            name = setup.datasets[0]
            progress(
                f"      ran {summary.robot} {summary.phase}: {name} "
                f"{summary.datasets[name].energy_j / 1e3:.2f} kJ"
            )
    return runs


def station_power_w(
    summaries: Sequence[RunSummary], dataset: str
) -> tuple[np.ndarray, np.ndarray] | None:
    """(t [s], the robots' summed power [W]) on the common grid (module docstring), up to the
    shortest run; None when a run lacks the data set."""
    if any(dataset not in r.power for r in summaries):
        return None
    n = min(len(r.power[dataset][1]) for r in summaries)
    t = summaries[0].power[dataset][0][:n]  # every run is resampled on the same grid from 0
    return t, np.sum([r.power[dataset][1][:n] for r in summaries], axis=0)


def station_peak_w(summaries: Sequence[RunSummary], dataset: str) -> float | None:
    """Peak of the summed power of all robots over the cycle [W] (state definition), on the
    common 1 kHz grid (each robot's trace interpolated there)."""
    summed = station_power_w(summaries, dataset)
    return None if summed is None else float(summed[1].max())


__all__ = [
    "POWER_GRID_S",
    "CycleSetup",
    "DatasetFigures",
    "RetimeJob",
    "RunJob",
    "RunSummary",
    "WrittenPrograms",
    "move_durations_from_run",
    "power_trace",
    "progress_bar",
    "retime_job",
    "run_cycles",
    "run_job",
    "released_starts",
    "save_modules",
    "station_peak_w",
    "station_power_w",
    "timed_program",
    "write_programs",
]
