"""The stochastic methods of Paper B, each with its Monte Carlo check (thesis §3.3, §4.2).

=================  ===============================================================
method             zone orders from … / timing by …
=================  ===============================================================
``normal``         given orders (default: minimum expected makespan) / normal approx.
``mean+normal``    the ``mean`` method (deterministic MINLP on E[D]) / normal approx.
``makespan+normal`` the minimum expected makespan (``makespan`` method) / normal approx.
``complete``       orders and timing together: every acyclic order timed by ``normal``
                   (small stations), or the nonconvex MINLP (BONMIN heuristic)
=================  ===============================================================

Every function returns an :class:`~stations.optimize.result.OptimizationResult` (objective = energy
[J]) whose ``details`` hold γ, the normal approximation's μ_T, σ_T and predicted
probability, and the Monte Carlo check: ``mc_probability``, ``mc_interval`` (Wilson 95 %),
``mc_samples`` and ``mc_seed``. Bounds are −inf: the problems are nonconvex, so no optimum
is proven.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from stations.chance.complete import build_complete, zone_orders_from_binaries
from stations.chance.normal import NormalTimingSolution, build_normal_timing, solve_normal_timing
from stations.errors import InfeasibleError, StationsError
from stations.model.graph import all_zone_orders
from stations.model.montecarlo import simulate_station
from stations.model.schedule import evaluate_schedule
from stations.optimize.cpsat import minimum_makespan_orders
from stations.optimize.mean import solve_mean
from stations.optimize.result import OptimizationResult
from stations.optimize.solver_output import captured_solver_output
from stations.optimize.timing import solve_timing

if TYPE_CHECKING:
    from stations.model.station import Station

#: Monte Carlo cycles of every check unless asked otherwise: the Wilson half-width at
#: p = 0.99 is 1.96·sqrt(0.99·0.01/10⁵) ≈ 0.0006.
DEFAULT_MC_SAMPLES = 100_000
DEFAULT_MC_SEED = 0


@dataclass(frozen=True)
class ChanceOptions:
    """The settings every stochastic method shares: the chance constraint P(T ≤ t_d) ≥ γ,
    the form of its tail, and the Monte Carlo check of the result.

    The ``solve_*`` functions keep these as keyword arguments (the public API, and
    :data:`stations.methods.METHODS`'s); inside, they travel as one value.

    Attributes:
        gamma: γ.
        deadline_s: t_d [s].
        tail: ``"product"`` or ``"clark"`` form of (3.5), see :mod:`stations.chance.normal`.
        mc_samples: Monte Carlo cycles of the check (0: no check).
        mc_seed: seed of the check.
    """

    gamma: float
    deadline_s: float
    tail: str = "product"
    mc_samples: int = DEFAULT_MC_SAMPLES
    mc_seed: int = DEFAULT_MC_SEED

    @classmethod
    def for_station(
        cls,
        station: Station,
        gamma: float | None = None,
        deadline_s: float | None = None,
        tail: str = "product",
        mc_samples: int = DEFAULT_MC_SAMPLES,
        mc_seed: int = DEFAULT_MC_SEED,
    ) -> ChanceOptions:
        """The options with γ and t_d taken from the station where they are None."""
        return cls(
            station.gamma if gamma is None else float(gamma),
            station.deadline_s if deadline_s is None else float(deadline_s),
            tail,
            mc_samples,
            mc_seed,
        )

    def keywords(self) -> dict[str, Any]:
        """The options as keyword arguments of the ``solve_*`` functions."""
        return dataclasses.asdict(self)


def monte_carlo_check(
    station: Station,
    zone_orders: Mapping[str, Sequence[str]],
    durations_s: Mapping[str, float],
    deadline_s: float,
    n_samples: int = DEFAULT_MC_SAMPLES,
    seed: int = DEFAULT_MC_SEED,
) -> dict[str, Any]:
    """P(T ≤ t_d) by simulation, as the entries added to a result's details and JSON."""
    samples = simulate_station(station, zone_orders, durations_s, n_samples, seed)
    est = samples.probability_within(deadline_s)
    return {
        **est.as_dict(),
        "mc_seed": int(seed),
        "mc_makespan_mean_s": samples.mean_s,
        "mc_makespan_std_s": samples.std_s,
    }


def _result(
    method: str,
    station: Station,
    zone_orders: Mapping[str, Sequence[str]],
    solution: NormalTimingSolution,
    options: ChanceOptions,
    t0: float,
) -> OptimizationResult:
    orders = {z: tuple(k) for z, k in zone_orders.items()}
    # Starts of the expected-duration schedule: what evaluate_schedule checks against the
    # deadline (the mean schedule's makespan is ≤ μ_T ≤ t_d, Clark's max being ≥ the max of
    # the means).
    starts = dict(evaluate_schedule(station, solution.durations_s, orders).starts_s)
    details: dict[str, Any] = {
        "solver": "ipopt",
        "return_status": solution.status,
        "gamma": options.gamma,
        "tail": options.tail,
        "normal_makespan_mean_s": solution.makespan_mean_s,
        "normal_makespan_sd_s": solution.makespan_sd_s,
        "normal_probability": solution.normal_probability,
        "ipopt_time_s": solution.solve_time_s,
        "chance_multiplier_j": solution.chance_multiplier_j,
    }
    if options.mc_samples > 0:
        details.update(
            monte_carlo_check(
                station,
                orders,
                solution.durations_s,
                options.deadline_s,
                options.mc_samples,
                options.mc_seed,
            )
        )
    status = "optimal" if solution.success else "error"
    message = (
        f"{method}: IPOPT {solution.status}, local optimum of a nonconvex NLP (no proven bound); "
        f"normal approximation P = {solution.normal_probability:.4f} for gamma = {options.gamma}"
    )
    if "mc_probability" in details:
        lo, hi = details["mc_interval"]
        message += f"; Monte Carlo P = {details['mc_probability']:.4f} [{lo:.4f}, {hi:.4f}]"
    return OptimizationResult(
        method=method,
        status=status,
        message=message,
        objective=solution.energy_j,
        objective_unit="J",
        bound=float("-inf"),
        durations_s=dict(solution.durations_s),
        starts_s=starts,
        zone_orders=orders,
        solve_time_s=time.perf_counter() - t0,
        station=station,
        deadline_s=options.deadline_s,
        details=details,
    )


def _mean_timing_start(station, orders, t_d) -> dict[str, float] | None:
    """IPOPT's start for the normal method: the mean-approximation timing for these orders.

    None (start at d̲) when that problem is infeasible or fails, e.g. for a deadline met only
    because the normal form credits no slack the means lack.
    """

    try:
        res = solve_timing(station, orders, t_d)
    except StationsError:
        return None
    return dict(res.durations_s) if res.status in ("optimal", "limit") else None


def solve_normal(
    station: Station,
    zone_orders: Mapping[str, Sequence[str]] | None = None,
    *,
    gamma: float | None = None,
    deadline_s: float | None = None,
    initial_durations_s: Mapping[str, float] | None = None,
    tail: str = "product",
    mc_samples: int = DEFAULT_MC_SAMPLES,
    mc_seed: int = DEFAULT_MC_SEED,
    method: str = "normal",
    time_limit_s: float | None = None,
) -> OptimizationResult:
    """Method ``normal``: chance-constrained timing for fixed zone orders (Paper B).

    Args:
        station: the station.
        zone_orders: block order per zone; None takes the minimum expected makespan's.
        gamma, deadline_s: γ and t_d (default: the station's).
        initial_durations_s: IPOPT's start (default: the ``timing`` method's solution for
            these orders, i.e. the mean approximation; d̲ if that fails).
        tail: ``"product"`` (default) or ``"clark"`` form of (3.5), see
            :mod:`stations.chance.normal`.
        mc_samples: Monte Carlo cycles of the check (0: no check).
        mc_seed: seed of the check.
        method: name recorded in the result (used by the combined methods).
        time_limit_s: IPOPT's wall-time limit [s] (None: none); stopped by it, the result is
            an ``error`` (its last iterate need not meet the chance constraint).

    Raises:
        InfeasibleError: the deadline cannot be met with probability γ even at d = d̲.
    """
    t0 = time.perf_counter()
    opts = ChanceOptions.for_station(station, gamma, deadline_s, tail, mc_samples, mc_seed)
    orders = minimum_makespan_orders(station) if zone_orders is None else zone_orders
    if initial_durations_s is None:
        initial_durations_s = _mean_timing_start(station, orders, opts.deadline_s)
    problem = build_normal_timing(
        station, orders, opts.gamma, opts.deadline_s, initial_durations_s, opts.tail, time_limit_s
    )
    return _result(method, station, orders, solve_normal_timing(problem), opts, t0)


def solve_mean_normal(
    station: Station,
    *,
    gamma: float | None = None,
    deadline_s: float | None = None,
    tail: str = "product",
    mc_samples: int = DEFAULT_MC_SAMPLES,
    mc_seed: int = DEFAULT_MC_SEED,
    time_limit_s: float | None = None,
) -> OptimizationResult:
    """Method ``mean+normal``: zone orders from ``mean`` at t_d, timing by ``normal``.

    IPOPT starts from the mean method's durations (thesis: "start from the mean solution").
    """

    t0 = time.perf_counter()
    opts = ChanceOptions.for_station(station, gamma, deadline_s, tail, mc_samples, mc_seed)
    mean = solve_mean(station, opts.deadline_s, time_limit_s=time_limit_s)
    try:
        result = solve_normal(
            station,
            mean.zone_orders,
            **opts.keywords(),
            initial_durations_s=mean.durations_s,
            method="mean+normal",
            time_limit_s=time_limit_s,
        )
    except InfeasibleError as e:
        orders = "; ".join(f"{z}: {' -> '.join(k)}" for z, k in mean.zone_orders.items())
        raise InfeasibleError(
            f"mean+normal: with the mean method's zone orders ({orders}): {e}"
        ) from e
    return _with_time(result, t0, {"orders_from": "mean", "mean_energy_j": mean.objective})


def solve_makespan_normal(
    station: Station,
    *,
    gamma: float | None = None,
    deadline_s: float | None = None,
    tail: str = "product",
    mc_samples: int = DEFAULT_MC_SAMPLES,
    mc_seed: int = DEFAULT_MC_SEED,
    time_limit_s: float | None = None,
) -> OptimizationResult:
    """Method ``makespan+normal``: orders of the minimum expected makespan, timing by normal."""
    t0 = time.perf_counter()
    opts = ChanceOptions.for_station(station, gamma, deadline_s, tail, mc_samples, mc_seed)
    result = solve_normal(
        station,
        minimum_makespan_orders(station, time_limit_s),
        **opts.keywords(),
        method="makespan+normal",
        time_limit_s=time_limit_s,
    )
    return _with_time(result, t0, {"orders_from": "makespan"})


#: Up to this many zone-order combinations, ``complete`` searches them all.
ENUMERATION_LIMIT = 256
#: Default wall-time limit of ``complete``'s search [s]: BONMIN's fixed limit before it was an
#: option.
COMPLETE_TIME_LIMIT_S = 120.0


def solve_complete(
    station: Station,
    *,
    gamma: float | None = None,
    deadline_s: float | None = None,
    tail: str = "product",
    solver: str = "auto",
    time_limit_s: float | None = None,
    mc_samples: int = DEFAULT_MC_SAMPLES,
    mc_seed: int = DEFAULT_MC_SEED,
    start: OptimizationResult | None = None,
) -> OptimizationResult:
    """Method ``complete``: zone orders and timing chosen together.

    Two searches over the orders, each timing an order by the normal method:

    - ``"enumerate"``: every acyclic combination of zone orders (exact over the orders, for
      small stations: B1–B3 have 16).
    - ``"bonmin"``: the nonconvex MINLP of :mod:`stations.chance.complete` (BONMIN B-BB, a
      heuristic), started from ``start``; its orders are then re-timed by ``normal``.
      On B1–B3 its NLPs met NaNs and BONMIN stopped with an error or overran its time
      limit, so it is not the default (see the module docstring of stations.chance.complete).

    ``"auto"`` enumerates up to ENUMERATION_LIMIT combinations, else uses BONMIN. Either way
    the search is seeded with ``start`` (default: the better of mean+normal and
    makespan+normal) and never returns a result with more energy than it.

    ``time_limit_s`` (None: 120 s) bounds the whole search: the enumeration stops at it with
    status ``limit`` and the best order found so far; BONMIN gets it as its own limit.

    Raises:
        InfeasibleError: no order meets the chance constraint even at d = d̲.
    """

    # Over 100 lines with its docstring: the two order searches share the seed, the best-so-far
    # and the final Monte Carlo check, which a split would pass around; BONMIN's part is
    # already _bonmin_orders.
    t0 = time.perf_counter()
    time_limit_s = COMPLETE_TIME_LIMIT_S if time_limit_s is None else float(time_limit_s)
    stopped = False
    opts = ChanceOptions.for_station(station, gamma, deadline_s, tail, mc_samples, mc_seed)
    t_d = opts.deadline_s
    # The candidates are checked by Monte Carlo once, the best at the end: none on the way.
    common = dataclasses.replace(opts, mc_samples=0).keywords()
    if start is None:
        seeds = []
        for f in (solve_mean_normal, solve_makespan_normal):
            try:
                seeds.append(f(station, **common))
            except InfeasibleError:
                pass
        seeds = [r for r in seeds if r.status == "optimal"]
        start = min(seeds, key=lambda r: r.objective) if seeds else None
    best, orders_from = start, "start"
    extra: dict[str, Any] = {}
    if solver == "auto":
        n_combos = 1
        for bs in station.blocks_by_zone.values():
            n_combos *= math.factorial(len(bs))
        solver = "enumerate" if n_combos <= ENUMERATION_LIMIT else "bonmin"
    if solver == "enumerate":
        tried = feasible = 0
        for orders in all_zone_orders(station, limit=ENUMERATION_LIMIT):
            if time.perf_counter() - t0 > time_limit_s:
                stopped = True
                break
            tried += 1
            try:
                candidate = solve_normal(
                    station,
                    orders,
                    method="complete",
                    initial_durations_s=None if start is None else start.durations_s,
                    **common,
                )
            except InfeasibleError:
                continue
            feasible += 1
            better = best is None or candidate.objective < best.objective - 1e-9
            if candidate.status == "optimal" and better:
                best, orders_from = candidate, "enumeration"
        extra = {"solver": "enumerate", "orders_tried": tried, "orders_feasible": feasible}
    elif solver == "bonmin":
        if start is None:
            raise InfeasibleError(
                f"complete: station {station.name!r} has no feasible start (mean+normal and "
                "makespan+normal both infeasible) for BONMIN"
            )
        candidate, extra = _bonmin_orders(station, start, opts, time_limit_s)
        if candidate is not None and candidate.objective <= best.objective:
            best, orders_from = candidate, "bonmin"
    else:
        raise StationsError(f"solver: {solver!r} is not one of auto, enumerate, bonmin")
    if best is None:
        raise InfeasibleError(
            f"complete: no zone order of station {station.name!r} meets P(T <= {t_d:.3f} s) "
            f">= {opts.gamma} even at d = d_min"
        )
    details = {**best.details, **extra, "orders_from": orders_from}
    if opts.mc_samples > 0:
        details.update(
            monte_carlo_check(
                station, best.zone_orders, best.durations_s, t_d, opts.mc_samples, opts.mc_seed
            )
        )
    message = "complete: " + best.message.split(": ", 1)[1].split("; Monte Carlo")[0]
    if "mc_probability" in details:
        lo, hi = details["mc_interval"]
        message += f"; Monte Carlo P = {details['mc_probability']:.4f} [{lo:.4f}, {hi:.4f}]"
    message += f"; orders from {orders_from}"
    if stopped:
        message += f"; enumeration stopped by the {time_limit_s:g} s limit after {tried} orders"
    return dataclasses.replace(
        best,
        method="complete",
        status="limit" if stopped and best.status == "optimal" else best.status,
        message=message,
        details=details,
        solve_time_s=time.perf_counter() - t0,
    )


def _bonmin_orders(
    station: Station, start: OptimizationResult, options: ChanceOptions, time_limit_s: float
) -> tuple[OptimizationResult | None, dict[str, Any]]:
    """BONMIN on the complete MINLP; returns (normal re-timing of its orders or None, details)."""
    problem = build_complete(
        station,
        options.gamma,
        options.deadline_s,
        start.durations_s,
        start.zone_orders,
        options.tail,
        time_limit_s,
    )
    t_bonmin = time.perf_counter()
    with captured_solver_output():
        try:
            sol = problem.opti.solve()
            ok = True
        except RuntimeError:
            ok = False
    try:
        status = str(problem.opti.stats().get("return_status", "unknown"))
    except RuntimeError:  # the solve failed before BONMIN reported a status
        status = "failed"
    extra = {
        "solver": "bonmin",
        "bonmin_status": status,
        "bonmin_time_s": time.perf_counter() - t_bonmin,
        "binaries": len(problem.pairs),
    }
    if not ok or problem.binaries is None:
        return None, extra
    y_values = np.atleast_1d(np.asarray(sol.value(problem.binaries), dtype=float))
    try:
        candidate = solve_normal(
            station,
            zone_orders_from_binaries(problem, y_values),
            **dataclasses.replace(options, mc_samples=0).keywords(),
            initial_durations_s=start.durations_s,
            method="complete",
        )
    except StationsError:  # includes InfeasibleError: BONMIN's orders are then dropped
        return None, extra
    return (candidate if candidate.status == "optimal" else None), extra


def _with_time(
    result: OptimizationResult, t0: float, extra: Mapping[str, Any]
) -> OptimizationResult:
    return dataclasses.replace(
        result, solve_time_s=time.perf_counter() - t0, details={**result.details, **extra}
    )
