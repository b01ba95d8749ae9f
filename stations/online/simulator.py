"""Execution simulator of station cycles with a timing controller in the loop (Paper D).

A cycle draws every stochastic part E_i (seeded, in operation index order as
:func:`stations.model.montecarlo.draw_makespans_s` does), then runs event by event: an
operation starts when all its predecessors in the DAG (robot order, precedences, the fixed
zone orders) have completed, lasts D_i = max(d_i + E_i, 0) with d_i asked of the controller
at its start, and the controller is told of every start and completion and ticked at its
re-solve instants. Between them it may change d_i of any operation that has not started.

Cycles are independent: with a fixed plan (no re-solve during the cycle) they are simulated
all at once by the vectorised Monte Carlo of :mod:`stations.model.montecarlo`; controlled
cycles are spread over worker processes.
"""

from __future__ import annotations

import heapq
import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from stations.errors import StationsError
from stations.model.graph import PrecedenceGraph, graph_of
from stations.model.montecarlo import draw_makespans_s, wilson_interval
from stations.online.controller import OnlineTimer

if TYPE_CHECKING:
    from stations.model.station import Station


def draw_deviations_s(station: Station, n_cycles: int, seed: int) -> np.ndarray:
    """Realised E_i of ``n_cycles`` cycles [s], 0 where deterministic. Shape (n_cycles, n).

    The draws are those :func:`stations.model.montecarlo.simulate_makespan` makes with the
    same seed (operation by operation, ``n_cycles`` at a time), so a fixed plan simulated
    here and there sees the same cycles.
    """
    if isinstance(n_cycles, bool) or not isinstance(n_cycles, int) or n_cycles <= 0:
        raise StationsError(f"n_cycles: {n_cycles!r} (need an integer > 0)")
    rng = np.random.default_rng(seed)
    out = np.zeros((n_cycles, len(station.operations)))
    for i, op in enumerate(station.operations):
        if op.stochastic is not None:
            out[:, i] = op.stochastic.sample(rng, n_cycles)
    return out


@dataclass(frozen=True)
class CycleRecord:
    """One simulated cycle.

    Attributes:
        makespan_s: T = max_i C_i [s].
        energy_j: Σ g_i(d_i) of the durations the robots ran [J].
        durations_s, starts_s, completions_s: d_i, S_i, C_i of every operation [s]. Shape (n,).
        resolves: re-solves during the cycle (not counting the shared plan at t = 0).
        failed_resolves: re-solves that kept the previous plan.
        solve_time_s: summed wall time of the re-solves [s]; max_solve_time_s: the longest.
    """

    makespan_s: float
    energy_j: float
    durations_s: np.ndarray = field(repr=False)
    starts_s: np.ndarray = field(repr=False)
    completions_s: np.ndarray = field(repr=False)
    resolves: int = 0
    failed_resolves: int = 0
    solve_time_s: float = 0.0
    max_solve_time_s: float = 0.0


def simulate_cycle(
    station: Station, graph: PrecedenceGraph, deviations_s: np.ndarray, timer: OnlineTimer
) -> CycleRecord:
    """Run one cycle event by event with ``timer`` deciding the durations.

    Args:
        station: the station.
        graph: its DAG with the zone orders the timer uses.
        deviations_s: realised E_i [s]. Shape (n,).
        timer: the controller; it is reset at t = 0.
    """
    n = len(station.operations)
    ids = station.operation_ids
    succs: list[list[int]] = [[] for _ in range(n)]
    waiting = [len(ps) for ps in graph.predecessors]
    for i, ps in enumerate(graph.predecessors):
        for p in ps:
            succs[p].append(i)
    timer.reset()
    d = np.zeros(n)
    start = np.full(n, math.nan)
    completion = np.full(n, math.nan)
    events: list[tuple[float, int]] = []

    def begin(i: int, t: float) -> None:
        d[i] = timer.started(ids[i], t).duration_s
        start[i] = t
        completion[i] = t + max(d[i] + float(deviations_s[i]), 0.0)
        heapq.heappush(events, (completion[i], i))

    for i in range(n):
        if waiting[i] == 0:
            begin(i, 0.0)
    while events:
        t_next = events[0][0]
        if timer.next_trigger_s < t_next:
            timer.tick(timer.next_trigger_s)
            continue
        t, i = heapq.heappop(events)
        timer.finished(ids[i], t)
        for j in succs[i]:
            waiting[j] -= 1
            if waiting[j] == 0:
                begin(j, t)
    records = timer.records
    return CycleRecord(
        float(np.max(completion)),
        station.energy_j(dict(zip(ids, d, strict=True))),
        d,
        start,
        completion,
        len(records),
        sum(1 for r in records if not r.success),
        float(sum(r.solve_time_s for r in records)),
        float(max((r.solve_time_s for r in records), default=0.0)),
    )


class _Column:
    """A sampler that hands back pre-drawn values (the simulator's own draws)."""

    def __init__(self, values: np.ndarray) -> None:
        self.values = values

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return self.values


def fixed_plan_makespans_s(
    graph: PrecedenceGraph, durations_s: np.ndarray, deviations_s: np.ndarray
) -> np.ndarray:
    """Makespans of cycles run with one fixed plan, all at once. Shape (n_cycles,).

    The vectorised counterpart of :func:`simulate_cycle` when nothing is re-solved
    (``D_i = d_i + E_i``; the event simulator also clips D_i at 0, which only matters for a
    normal E_i drawn below −d_i).
    """
    n_cycles, n = deviations_s.shape
    parts = [_Column(np.ascontiguousarray(deviations_s[:, i])) for i in range(n)]
    return draw_makespans_s(graph, durations_s, parts, n_cycles, np.random.default_rng(0))


@dataclass(frozen=True)
class TimerSettings:
    """How to build an :class:`OnlineTimer` (picklable, for worker processes)."""

    gamma: float
    zone_orders: dict[str, tuple[str, ...]]
    deadline_s: float
    n_opt: int = 1
    trigger: str = "interval"
    solve_budget_s: float | None = 0.05

    def build(self, station: Station) -> OnlineTimer:
        return OnlineTimer(
            station,
            self.gamma,
            zone_orders=self.zone_orders,
            deadline_s=self.deadline_s,
            n_opt=self.n_opt,
            trigger=self.trigger,
            solve_budget_s=self.solve_budget_s,
        )

    @property
    def offline(self) -> bool:
        """True when nothing is re-solved during a cycle (n_opt = 1, interval trigger)."""
        return self.trigger == "interval" and self.n_opt == 1


@dataclass(frozen=True)
class CycleBatch:
    """Many simulated cycles of one controller setting.

    Attributes:
        makespan_s, energy_j: per cycle. Shape (n_cycles,).
        resolves, failed_resolves: per cycle. Shape (n_cycles,).
        max_solve_time_s: longest re-solve over all cycles [s].
        mean_solve_time_s: mean wall time of a re-solve [s] (nan: none).
        initial_energy_j: Σ g_i of the plan at t = 0 [J].
        wall_time_s: wall time of the whole batch [s].
    """

    makespan_s: np.ndarray
    energy_j: np.ndarray
    resolves: np.ndarray
    failed_resolves: np.ndarray
    max_solve_time_s: float
    mean_solve_time_s: float
    initial_energy_j: float
    wall_time_s: float

    @property
    def n_cycles(self) -> int:
        return int(self.makespan_s.size)

    def summary(
        self, deadline_s: float, fastest_energy_j: float, confidence: float = 0.95
    ) -> dict[str, Any]:
        """Energy, makespan distribution and deadline misses, as ``esig online --json`` prints.

        Args:
            deadline_s: t_d [s].
            fastest_energy_j: Σ g_i(d̲_i) [J], the reference of ``relative_energy``.
            confidence: level of the Wilson interval of P(T ≤ t_d).
        """
        met = int(np.count_nonzero(self.makespan_s <= deadline_s))
        lo, hi = wilson_interval(met, self.n_cycles, confidence)
        energy = float(self.energy_j.mean())
        q = np.quantile(self.makespan_s, [0.5, 0.95, 0.99])
        return {
            "cycles": self.n_cycles,
            "energy_j": energy,
            "relative_energy": energy / fastest_energy_j,
            "initial_plan_energy_j": self.initial_energy_j,
            "p_meet": met / self.n_cycles,
            "p_meet_lower": lo,
            "p_meet_upper": hi,
            "confidence": confidence,
            "deadline_misses": self.n_cycles - met,
            "makespan_mean_s": float(self.makespan_s.mean()),
            "makespan_variance_s2": float(self.makespan_s.var(ddof=1))
            if self.n_cycles > 1
            else 0.0,
            "makespan_quantiles_s": {"0.5": q[0], "0.95": q[1], "0.99": q[2]},
            "makespan_max_s": float(self.makespan_s.max()),
            "resolves_per_cycle": float(self.resolves.mean()),
            "failed_resolves": int(self.failed_resolves.sum()),
            "mean_solve_time_s": None
            if math.isnan(self.mean_solve_time_s)
            else self.mean_solve_time_s,
            "max_solve_time_s": self.max_solve_time_s,
            "wall_time_s": self.wall_time_s,
        }


def _run_chunk(args: tuple) -> tuple:
    station, settings, deviations = args
    timer = settings.build(station)
    graph = graph_of(station, settings.zone_orders)
    out = [simulate_cycle(station, graph, row, timer) for row in deviations]
    return (
        np.array([c.makespan_s for c in out]),
        np.array([c.energy_j for c in out]),
        np.array([c.resolves for c in out]),
        np.array([c.failed_resolves for c in out]),
        max((c.max_solve_time_s for c in out), default=0.0),
        float(sum(c.solve_time_s for c in out)),
        timer.initial_solution.energy_j,
    )


def run_cycles(
    station: Station,
    settings: TimerSettings,
    deviations_s: np.ndarray,
    workers: int = 1,
) -> CycleBatch:
    """Simulate one cycle per row of ``deviations_s`` under ``settings``.

    Args:
        station: the station.
        settings: the controller.
        deviations_s: realised E_i per cycle [s]. Shape (n_cycles, n), from
            :func:`draw_deviations_s` (the same rows for every setting: common random numbers).
        workers: processes for controlled cycles (the offline plan is vectorised).
    """
    t0 = time.perf_counter()
    deviations_s = np.asarray(deviations_s, dtype=float)
    if deviations_s.ndim != 2 or deviations_s.shape[1] != len(station.operations):
        raise StationsError(
            f"run_cycles: deviations_s has shape {deviations_s.shape} "
            f"(need (n_cycles, {len(station.operations)}))"
        )
    if settings.offline:
        timer = settings.build(station)
        graph = graph_of(station, settings.zone_orders)
        plan = timer.initial_solution.durations_s
        makespans = fixed_plan_makespans_s(graph, plan, deviations_s)
        k = deviations_s.shape[0]
        energy = np.full(k, timer.initial_solution.energy_j)
        zeros = np.zeros(k, dtype=int)
        return CycleBatch(
            makespans,
            energy,
            zeros,
            zeros,
            0.0,
            math.nan,
            energy[0] if k else math.nan,
            time.perf_counter() - t0,
        )
    chunks = np.array_split(deviations_s, max(1, min(workers, deviations_s.shape[0])))
    jobs = [(station, settings, c) for c in chunks if c.shape[0]]
    if len(jobs) == 1:
        parts = [_run_chunk(jobs[0])]
    else:
        with ProcessPoolExecutor(max_workers=len(jobs)) as pool:
            parts = list(pool.map(_run_chunk, jobs))
    resolves = np.concatenate([p[2] for p in parts])
    total_solves = int(resolves.sum())
    return CycleBatch(
        np.concatenate([p[0] for p in parts]),
        np.concatenate([p[1] for p in parts]),
        resolves,
        np.concatenate([p[3] for p in parts]),
        max(p[4] for p in parts),
        sum(p[5] for p in parts) / total_solves if total_solves else math.nan,
        parts[0][6],
        time.perf_counter() - t0,
    )
