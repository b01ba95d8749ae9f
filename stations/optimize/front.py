"""The energy–deadline front: the minimum energy for every deadline, and its slope (issue 18).

A planner's question is not "the optimum at t_d" but "what does one more second buy". The
front E*(t_d) runs from the minimum makespan t̲ (every operation at d̲; below it no schedule
exists) to the *saturation deadline* t̄, the minimum makespan with every operation at its
energy-minimal duration d*_i = argmin g_i on [d̲_i, d̄_i]: beyond t̄ every operation sits at its
own minimum, so no energy is saved. Both ends are exact minimum makespans (method
``makespan``).

Each point is the method ``mean`` (BONMIN, exact on the convex MINLP) at that deadline,
started from the neighbouring point's schedule (its starts and so its zone orders), and its
slope dE*/dt_d is the deadline's multiplier in the fixed-order problem of the point's zone
orders (:func:`stations.optimize.timing.deadline_marginal_j_per_s`), which also certifies the
point's energy by its Lagrangian dual bound. Where the slope jumps (an operation reaches a
bound, or t̄ when some d*_i is its upper bound) the multiplier is a subgradient: a value
between the two one-sided slopes. E*(t_d) is non-increasing (a longer deadline keeps
every schedule feasible). For fixed zone orders it is convex (the perturbation function of a
convex problem); over zone orders it is the minimum of convex pieces, so it may have
concave kinks where the best orders change: the tests check convexity only where the orders
stay the same.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from stations.errors import StationsError
from stations.model.schedule import evaluate_schedule
from stations.model.station import Station
from stations.optimize.cpsat import solve_minimum_makespan
from stations.optimize.makespan import TIME_LIMIT_S as MAKESPAN_TIME_LIMIT_S
from stations.optimize.mean import solve_mean
from stations.optimize.relaxation import energy_minimising_duration_s
from stations.optimize.result import OptimizationResult
from stations.optimize.timing import solve_timing

#: Points of a front unless asked otherwise (the issue's benchmark: 20 points of Station A).
DEFAULT_POINTS = 20
#: Relative offset above the minimum makespan at which its right-hand slope is taken: 1e-6
#: of t̲ (57 µs on Station A) is far above IPOPT's 1e-9 tolerance and far below any
#: change of the active set a front resolves.
RIGHT_OF_MINIMUM = 1e-6


@dataclass(frozen=True)
class FrontPoint:
    """One deadline of the front.

    Attributes:
        deadline_s: t_d [s].
        energy_j: E*(t_d) [J] (the ``mean`` result's energy).
        marginal_j_per_s: dE*/dt_d [J/s] (≤ 0), None when the fixed-order re-solve failed.
        status: the ``mean`` result's status (``optimal`` or ``limit``).
        bound_j: its proven lower bound [J].
        result: the full result (schedule, zone orders, solver details).
    """

    deadline_s: float
    energy_j: float
    marginal_j_per_s: float | None
    status: str
    bound_j: float
    result: OptimizationResult = field(repr=False)

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "deadline_s": self.deadline_s,
            "energy_j": self.energy_j,
            "marginal_j_per_s": self.marginal_j_per_s,
            "status": self.status,
            "bound_j": self.bound_j,
            "gap": self.result.gap,
            "makespan_s": self.result.makespan_s,
        }


@dataclass(frozen=True)
class EnergyFront:
    """The front of a station (see the module docstring).

    Attributes:
        station: the station.
        points: the points, by increasing deadline.
        minimum_makespan_s: t̲ [s].
        saturation_deadline_s: t̄ [s].
        solve_time_s: wall time of the whole front [s].
    """

    station: Station = field(repr=False)
    points: tuple[FrontPoint, ...]
    minimum_makespan_s: float
    saturation_deadline_s: float
    solve_time_s: float

    def to_json_dict(self) -> dict[str, Any]:
        """The object ``esig pareto --json`` prints."""
        return {
            "station": self.station.name,
            "method": "mean",
            "minimum_makespan_s": self.minimum_makespan_s,
            "saturation_deadline_s": self.saturation_deadline_s,
            "energy_at_minimum_makespan_j": self.points[0].energy_j if self.points else None,
            "solve_time_s": self.solve_time_s,
            "points": [p.to_json_dict() for p in self.points],
        }

    def slope_at(self, deadline_s: float) -> float | None:
        """dE*/dt_d [J/s] of the point nearest to ``deadline_s``."""
        if not self.points:
            return None
        return min(self.points, key=lambda p: abs(p.deadline_s - deadline_s)).marginal_j_per_s


def saturation_deadline_s(station: Station, *, time_limit_s: float | None = None) -> float:
    """t̄ [s]: the minimum makespan with every operation at d*_i (module docstring)."""
    relaxed = []
    for op in station.operations:
        d_star = energy_minimising_duration_s(op)
        relaxed.append(dataclasses.replace(op, d_min_s=d_star, d_max_s=None, signature=None))
    at_minimum = dataclasses.replace(station, operations=tuple(relaxed))
    result = solve_minimum_makespan(at_minimum, time_limit_s=time_limit_s)
    return float(result.objective)


def deadline_front(
    station: Station,
    *,
    t_from_s: float | None = None,
    t_to_s: float | None = None,
    n_points: int = DEFAULT_POINTS,
    deadlines_s: Any = None,
    time_limit_s: float = 600.0,
) -> EnergyFront:
    """E*(t_d) on ``n_points`` deadlines from ``t_from_s`` (default t̲) to ``t_to_s`` (t̄).

    Args:
        station: a station with signatures.
        t_from_s, t_to_s: ends of the deadline range [s]; t_from below t̲ is an error.
        n_points: number of evenly spaced deadlines (≥ 2), unless ``deadlines_s`` is given.
        deadlines_s: explicit deadlines [s] (sorted here).
        time_limit_s: BONMIN's time limit per point [s].

    Raises:
        StationsError: bad range; InfeasibleError: a deadline below the minimum makespan.
    """
    t0 = time.perf_counter()
    fastest = solve_minimum_makespan(station, time_limit_s=min(MAKESPAN_TIME_LIMIT_S, time_limit_s))
    if fastest.status != "optimal":
        raise StationsError(
            f"station {station.name}: minimum makespan not proven within the limit "
            f"({fastest.message}); the front needs its lower end"
        )
    t_min = float(fastest.objective)
    try:
        saturation = saturation_deadline_s(station)
    except StationsError:
        if t_to_s is None and deadlines_s is None:
            raise
        saturation = math.nan  # no d* for some operation: the caller gave the upper end
    if deadlines_s is None:
        lo = t_min if t_from_s is None else float(t_from_s)
        hi = saturation if t_to_s is None else float(t_to_s)
        if not (isinstance(n_points, int) and n_points >= 2):
            raise StationsError(f"points: {n_points!r}; need an integer >= 2")
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
            raise StationsError(f"deadline range [{lo:.6g}, {hi:.6g}] s is empty")
        deadlines = np.linspace(lo, hi, n_points)
    else:
        deadlines = np.sort(np.asarray(deadlines_s, dtype=float))
        if deadlines.size == 0 or not np.all(np.isfinite(deadlines)):
            raise StationsError(f"deadlines: {deadlines_s!r} are not finite numbers")
    if deadlines[0] < t_min * (1 - 1e-12):
        raise StationsError(
            f"deadline {deadlines[0]:.6g} s is below the minimum makespan {t_min:.6g} s"
        )
    points: list[FrontPoint] = []
    starts = dict(fastest.starts_s)
    for t_d in deadlines:
        t_d = max(float(t_d), t_min)  # t̲ itself, not an ulp below it
        result = solve_mean(
            station, t_d, time_limit_s=time_limit_s, fastest=fastest, initial_starts_s=starts
        )
        starts = dict(result.starts_s)  # warm start of the next point
        points.append(_point(station, t_d, result, right_of_minimum=t_d <= t_min))
    return EnergyFront(
        station=station,
        points=tuple(points),
        minimum_makespan_s=t_min,
        saturation_deadline_s=saturation,
        solve_time_s=time.perf_counter() - t0,
    )


def deadline_slope_j_per_s(
    station: Station, result: OptimizationResult, *, right_of_minimum: bool | None = None
) -> float | None:
    """dE*/dt_d [J/s] at ``result``'s deadline, its zone orders fixed (None if IPOPT fails).

    The fixed-order NLP at the same deadline (whose optimum the MINLP's is) gives it as the
    deadline's multiplier. At the smallest makespan of those orders every critical path is
    tight at d̲, the multipliers are not unique (IPOPT returns an arbitrarily large one), and
    only the right-hand slope exists: it is taken at t_d·(1 + RIGHT_OF_MINIMUM), where the
    problem is regular again. ``right_of_minimum`` None decides that from the orders.
    """
    t_d = float(result.deadline_s)
    if right_of_minimum is None:
        fastest = evaluate_schedule(station, {}, result.zone_orders, deadline_s=None)
        right_of_minimum = fastest.earliest_makespan_s >= t_d * (1 - 1e-9)
    at = t_d * (1 + RIGHT_OF_MINIMUM) if right_of_minimum else t_d
    fixed = solve_timing(station, result.zone_orders, at)
    marginal = fixed.details.get("deadline_marginal_j_per_s")
    return None if marginal is None else float(marginal)


def _point(
    station: Station, t_d: float, result: OptimizationResult, *, right_of_minimum: bool
) -> FrontPoint:
    """A front point with its slope (:func:`deadline_slope_j_per_s`)."""
    marginal = deadline_slope_j_per_s(station, result, right_of_minimum=right_of_minimum)
    return FrontPoint(
        deadline_s=t_d,
        energy_j=float(result.objective),
        marginal_j_per_s=marginal,
        status=result.status,
        bound_j=float(result.bound),
        result=result,
    )


__all__ = [
    "DEFAULT_POINTS",
    "EnergyFront",
    "FrontPoint",
    "deadline_front",
    "deadline_slope_j_per_s",
    "energy_minimising_duration_s",
    "saturation_deadline_s",
]
