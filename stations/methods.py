"""The station optimisers by name, deterministic (thesis §3.3) and chance-constrained (Paper B).

Each method is a function ``(station, deadline_s=None, zone_orders=None, **options) ->
OptimizationResult``; :data:`METHODS` maps the CLI's names to them, in one literal table
whose keys are :data:`stations.method_names.METHOD_NAMES` (the CLI reads the names there, so
that building its parser loads no solver). The stochastic methods take ``gamma``,
``mc_samples``, ``mc_seed`` and ``tail`` by keyword.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from stations.chance.methods import (
    solve_complete,
    solve_makespan_normal,
    solve_mean_normal,
    solve_normal,
)
from stations.errors import StationsError
from stations.method_names import METHOD_NAMES, STOCHASTIC_METHODS
from stations.model.station import Station
from stations.optimize.cpsat import solve_makespan_cpsat, solve_minimum_makespan
from stations.optimize.cyclic import solve_baseline, solve_cycle
from stations.optimize.mean import solve_mean
from stations.optimize.relaxation import SOURCE as RELAXATION_SOURCE
from stations.optimize.relaxation import separable_bound_j
from stations.optimize.result import OptimizationResult
from stations.optimize.timing import solve_timing

Method = Callable[..., OptimizationResult]

#: The methods that take a cyclic station (:mod:`stations.optimize.cyclic`); the stochastic
#: ones and the minimum-makespan ones refuse it.
CYCLIC_METHODS = ("timing", "mean")


def _timing(
    station: Station,
    deadline_s: float | None = None,
    zone_orders: Mapping[str, Sequence[str]] | None = None,
    time_limit_s: float | None = None,
) -> OptimizationResult:
    if station.is_cyclic:
        if zone_orders is not None:
            raise StationsError(
                "method timing on a cyclic station keeps the zone shifts of its fastest cycle; "
                "zone orders cannot be given"
            )
        station = station if deadline_s is None else station.with_deadline(deadline_s)
        baseline = solve_baseline(station)  # its zone shifts are the fastest cycle's
        shifts = baseline.details["zone_shifts"]
        result = solve_cycle(station, "timing", shifts, time_limit_s=time_limit_s)
        return result.with_baseline(baseline)
    return solve_timing(station, zone_orders, deadline_s, time_limit_s=time_limit_s)


def _mean(
    station: Station,
    deadline_s: float | None = None,
    zone_orders: Mapping[str, Sequence[str]] | None = None,
    time_limit_s: float | None = None,
) -> OptimizationResult:
    if zone_orders is not None:
        raise StationsError("method mean chooses the zone orders itself; use timing to fix them")
    if station.is_cyclic:
        station = station if deadline_s is None else station.with_deadline(deadline_s)
        result = solve_cycle(station, "mean", time_limit_s=time_limit_s)
        return result.with_baseline(solve_baseline(station))
    return solve_mean(station, deadline_s, time_limit_s=time_limit_s)


def _minimum_makespan(name: str, solve: Callable[..., OptimizationResult]) -> Method:
    """A minimum-makespan method (the zone orders its own, a deadline only compared)."""

    def method(
        station: Station,
        deadline_s: float | None = None,
        zone_orders: Mapping[str, Sequence[str]] | None = None,
        time_limit_s: float | None = None,
    ) -> OptimizationResult:
        if zone_orders is not None:
            raise StationsError(f"method {name} chooses the zone orders itself")
        if deadline_s is not None:
            station = station.with_deadline(deadline_s)
        return solve(station, time_limit_s=time_limit_s)

    method.__name__ = f"optimize_{name.replace('-', '_')}"
    method.__doc__ = solve.__doc__
    return method


def _normal(
    station: Station,
    deadline_s: float | None = None,
    zone_orders: Mapping[str, Sequence[str]] | None = None,
    **options: Any,
) -> OptimizationResult:
    return solve_normal(station, zone_orders, deadline_s=deadline_s, **options)


def _choosing_orders(name: str, fn: Callable[..., OptimizationResult]) -> Method:
    """A stochastic method that chooses the zone orders itself, in the registry's signature."""

    def method(
        station: Station,
        deadline_s: float | None = None,
        zone_orders: Mapping[str, Sequence[str]] | None = None,
        **options: Any,
    ) -> OptimizationResult:
        if zone_orders is not None:
            raise StationsError(f"method {name} chooses the zone orders itself")
        return fn(station, deadline_s=deadline_s, **options)

    method.__name__ = f"optimize_{name.replace('+', '_')}"
    method.__doc__ = fn.__doc__
    return method


METHODS: dict[str, Method] = {
    "timing": _timing,
    "mean": _mean,
    "makespan": _minimum_makespan("makespan", solve_minimum_makespan),
    "makespan-cpsat": _minimum_makespan("makespan-cpsat", solve_makespan_cpsat),
    "normal": _normal,
    "mean+normal": _choosing_orders("mean+normal", solve_mean_normal),
    "makespan+normal": _choosing_orders("makespan+normal", solve_makespan_normal),
    "complete": _choosing_orders("complete", solve_complete),
}
"""Method name → function, keys in the order of :data:`METHOD_NAMES` (``--method``)."""


def optimize(
    station: Station,
    method: str = "mean",
    deadline_s: float | None = None,
    zone_orders: Mapping[str, Sequence[str]] | None = None,
    **options: object,
) -> OptimizationResult:
    """Run the named method on ``station``.

    Args:
        station: the station.
        method: a key of :data:`METHODS`.
        deadline_s: t_d [s]; None takes the station's.
        zone_orders: fixed zone orders (only for methods that take them, e.g. ``timing``).
        **options: method-specific options (``gamma`` for the stochastic methods,
            ``time_limit_s`` for every method), passed through by keyword.

    A result whose solver proves no bound (a local optimum of the chance-constrained methods,
    a solve stopped at its time limit) gets the bound of
    :func:`stations.optimize.relaxation.separable_bound_j`, with ``bound_source`` saying so.

    Raises:
        StationsError: unknown method or option (the message lists the known methods).
        InfeasibleError: the deadline cannot be met.
    """
    try:
        fn = METHODS[method]
    except KeyError:
        raise StationsError(f"method: {method!r} is not one of {', '.join(METHODS)}") from None
    if station.is_cyclic and method not in CYCLIC_METHODS:
        raise StationsError(
            f"method {method}: station {station.name} is cyclic (cycle time, lags, power-saving "
            f"modes); the methods for cyclic stations are {', '.join(CYCLIC_METHODS)}"
        )
    try:
        result = fn(station, deadline_s=deadline_s, zone_orders=zone_orders, **options)
    except TypeError as e:
        if options and "unexpected keyword argument" in str(e):
            raise StationsError(
                f"method {method}: does not take option(s) {', '.join(sorted(options))}"
            ) from e
        raise
    return with_relaxation_bound(result)


def with_relaxation_bound(result: OptimizationResult) -> OptimizationResult:
    """``result`` with the separable relaxation's bound where its solver proved none."""
    if result.objective_unit != "J" or math.isfinite(result.bound) or result.deadline_s is None:
        return result
    if result.station.is_cyclic:  # its robots' chains wrap around the cycle: no such bound
        return result
    gamma = result.details.get("gamma") if result.is_chance_constrained else None
    bound = separable_bound_j(result.station, result.deadline_s, gamma)
    if not math.isfinite(bound):
        return result
    return dataclasses.replace(result, bound=bound, bound_source=RELAXATION_SOURCE)


__all__ = ["METHODS", "METHOD_NAMES", "STOCHASTIC_METHODS", "Method", "optimize"]
