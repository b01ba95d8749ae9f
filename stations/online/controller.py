"""OnlineTimer: the timing controller that runs beside the cell (Paper D, thesis §5.2–5.3).

A cell controller tells it when operations start and finish, and asks it how long the next
operation should last. At each re-solve instant it solves the remaining problem of
:mod:`stations.online.remaining` (shrinking horizon, running operations through their
conditional moments, Paper B's chance constraint) warm-started from the previous solution.

Re-solve triggers (``trigger``):

- ``"interval"``: at t = k·Δt, Δt = t_d / n_opt, k = 0 … n_opt − 1 (Paper D); n_opt = 1 is
  the offline plan.
- ``"completion"``: at t = 0 and after every completion (Paper E's rule).
- ``"both"``.

A re-solve that IPOPT does not finish within ``solve_budget_s`` (or that fails) keeps the
previous plan; the first plan, at t = 0, is solved without a budget and shared by every cycle
(the state at t = 0 is the same in every cycle).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from stations.errors import StationsError
from stations.online.remaining import (
    ExecutionState,
    RemainingProblem,
    RemainingSolution,
    build_remaining_problem,
    solve_remaining,
)
from stations.optimize.cpsat import minimum_makespan_orders

if TYPE_CHECKING:
    from stations.model.station import Station

TRIGGERS = ("interval", "completion", "both")

#: Wall-time budget of one re-solve [s]. Estimated: operations last about a second (moves of
#: 0.6–2 s, welds of 1.3–1.5 s), so a plan that arrives within 50 ms still concerns operations
#: that have not started; the issue's bound on the warm re-solve.
DEFAULT_SOLVE_BUDGET_S = 0.05


@dataclass(frozen=True)
class PlannedDuration:
    """What the cell runs next for one operation.

    Attributes:
        duration_s: d_i [s], the deterministic part of the duration.
        speed_scale: d̲_i / d_i, the factor on the programmed speed if the move's time were
            inversely proportional to its speed (first order; a signature library maps d_i to
            the exact parameter, see ``speed_for_duration``).
        setting: what ``speed_for_duration(op_id, d_i)`` returned, or None.
    """

    duration_s: float
    speed_scale: float
    setting: object = None


@dataclass(frozen=True)
class ResolveRecord:
    """One re-solve: when, how it ended and what it cost."""

    time_s: float
    status: str
    success: bool
    solve_time_s: float
    iterations: int
    planned_energy_j: float
    slack_s: float


class OnlineTimer:
    """Re-optimise the durations of a running station cycle.

    Example::

        timer = OnlineTimer(station, gamma=0.99, n_opt=8)
        timer.reset()                        # a new cycle starts at t = 0
        d = timer.started("R1_m0", 0.0)      # PlannedDuration to run
        timer.finished("R1_m0", 1.27)
        timer.tick(1.27)                     # runs the re-solves due by t = 1.27 s

    Args:
        station: operations with signatures and stochastic parts.
        gamma: γ of P(T ≤ t_d) ≥ γ (default ``station.gamma``).
        zone_orders: the fixed zone orders (default: the orders of the minimum expected
            makespan, as the unoptimised station runs them).
        deadline_s: t_d [s] (default ``station.deadline_s``).
        n_opt: re-solves per cycle for the interval trigger (Δt = t_d / n_opt).
        trigger: ``"interval"``, ``"completion"`` or ``"both"``.
        solve_budget_s: IPOPT's wall-time limit per re-solve [s]; None: no limit.
        speed_for_duration: optional map (op_id, d_i) → motion setting (e.g. a sigfit
            signature's ``parameter_for_duration``), reported in :class:`PlannedDuration`.
        problem: a built remaining problem to reuse (it fixes orders, γ and t_d).
    """

    def __init__(
        self,
        station: Station,
        gamma: float | None = None,
        *,
        zone_orders: Mapping[str, Sequence[str]] | None = None,
        deadline_s: float | None = None,
        n_opt: int = 1,
        trigger: str = "interval",
        solve_budget_s: float | None = DEFAULT_SOLVE_BUDGET_S,
        speed_for_duration: Callable[[str, float], object] | None = None,
        problem: RemainingProblem | None = None,
    ) -> None:
        if trigger not in TRIGGERS:
            raise StationsError(f"trigger: {trigger!r} is not one of {', '.join(TRIGGERS)}")
        if isinstance(n_opt, bool) or not isinstance(n_opt, int) or n_opt < 1:
            raise StationsError(f"n_opt: {n_opt!r} (need an integer >= 1)")
        if solve_budget_s is not None and not (
            solve_budget_s > 0 and math.isfinite(solve_budget_s)
        ):
            raise StationsError(f"solve_budget_s: {solve_budget_s!r} (need > 0 s or None)")
        if problem is None:
            problem = build_remaining_problem(
                station,
                default_zone_orders(station, zone_orders),
                gamma,
                deadline_s,
                solve_budget_s,
            )
        self.station = station
        self.problem = problem
        self.n_opt = n_opt
        self.trigger = trigger
        self.speed_for_duration = speed_for_duration
        self.interval_s = problem.deadline_s / n_opt
        n = len(station.operations)
        self._fastest = np.array([op.d_min_s for op in station.operations])
        state0 = ExecutionState(0.0, {}, {}, self._fastest.copy())
        # The t = 0 plan is the same for every cycle: solved once, cold and without a time
        # budget (before the cell starts), and kept as the first plan of each cycle.
        first = solve_remaining(problem, state0)
        self.initial_solution = first
        self._n = n
        self.records: list[ResolveRecord] = []
        self.reset()

    # ------------------------------------------------------------------ cycle
    def reset(self) -> None:
        """Start a new cycle at t = 0 with the offline plan."""
        self._started: dict[int, float] = {}
        self._finished: dict[int, float] = {}
        self._solution: RemainingSolution = self.initial_solution
        self._plan = self.initial_solution.durations_s.copy()
        self._next_interval = 1 if self.trigger in ("interval", "both") else None
        self.records = []

    @property
    def plan_s(self) -> dict[str, float]:
        """d_i of every operation in the current plan [s]."""
        return {op.id: float(self._plan[k]) for k, op in enumerate(self.station.operations)}

    @property
    def next_trigger_s(self) -> float:
        """The next interval re-solve instant [s] (inf when none is left)."""
        if self._next_interval is None or self._next_interval >= self.n_opt:
            return math.inf
        return self._next_interval * self.interval_s

    def duration(self, op_id: str) -> PlannedDuration:
        """The duration (and speed setting) planned for ``op_id``."""
        k = self.station.index(op_id)
        d = float(self._plan[k])
        scale = self._fastest[k] / d if d > 0 else 1.0
        setting = None
        if self.speed_for_duration is not None and self.station.operations[k].is_timed:
            setting = self.speed_for_duration(op_id, d)
        return PlannedDuration(d, scale, setting)

    def started(self, op_id: str, time_s: float) -> PlannedDuration:
        """Record that ``op_id`` started at ``time_s``; returns its duration, now fixed."""
        k = self.station.index(op_id)
        if k in self._started:
            raise StationsError(f"started: {op_id!r} already started at {self._started[k]} s")
        self._started[k] = float(time_s)
        return self.duration(op_id)

    def finished(self, op_id: str, time_s: float) -> ResolveRecord | None:
        """Record that ``op_id`` finished at ``time_s``; re-solves on the completion trigger."""
        k = self.station.index(op_id)
        if k not in self._started:
            raise StationsError(f"finished: {op_id!r} was never started")
        if time_s < self._started[k]:
            raise StationsError(
                f"finished: {op_id!r} at {time_s} s, before its start {self._started[k]} s"
            )
        self._finished[k] = float(time_s)
        if self.trigger in ("completion", "both") and len(self._finished) < self._n:
            return self.resolve(time_s)
        return None

    def tick(self, time_s: float) -> list[ResolveRecord]:
        """Run the interval re-solves due by ``time_s`` (one solve even if several are due)."""
        if self.next_trigger_s > time_s:
            return []
        while self.next_trigger_s <= time_s:
            self._next_interval += 1
        return [self.resolve(time_s)]

    def resolve(self, time_s: float) -> ResolveRecord:
        """Re-solve the remaining problem at ``time_s``; a failed solve keeps the plan."""
        state = ExecutionState(float(time_s), self._started, self._finished, self._plan)
        sol = solve_remaining(self.problem, state, self._solution)
        if sol.success:
            self._plan = sol.durations_s
            self._solution = sol
        record = ResolveRecord(
            float(time_s),
            sol.status,
            sol.success,
            sol.solve_time_s,
            sol.iterations,
            sol.energy_j,
            sol.slack_s,
        )
        self.records.append(record)
        return record


def default_zone_orders(
    station: Station, zone_orders: Mapping[str, Sequence[str]] | None = None
) -> dict[str, tuple[str, ...]]:
    """The given zone orders as tuples; None: the orders of the minimum expected makespan
    (how the unoptimised station runs, as in Paper B's experiment)."""
    if zone_orders is None:
        zone_orders = minimum_makespan_orders(station)
    return {z: tuple(v) for z, v in zone_orders.items()}
