"""Method ``timing``: energy-optimal durations for fixed zone orders (convex NLP, IPOPT).

With the zone orders fixed the constraints are linear and Σ g_i(d_i) is convex (ψ1, ψ3 ≥ 0),
so IPOPT's KKT point is the global optimum (thesis §3.3; model in
:mod:`stations.optimize.energy_problem`). The KKT conditions say that every operation with
slack left at its upper bound or with g_i'(d_i) = 0, and that operations sharing a critical
path meet at equal marginal energy g_i'(d_i) = −λ — the identity the tests check.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from stations.errors import InfeasibleError
from stations.model.graph import CycleFound, earliest_starts, predecessor_lists, topological_order
from stations.model.station import Station
from stations.optimize.cpsat import solve_minimum_makespan
from stations.optimize.energy_problem import (
    EnergyProblem,
    box_upper_multipliers,
    build_energy_problem,
    dual_bound_j,
    extract_schedule,
    multipliers,
    restore_feasibility,
)
from stations.optimize.result import OptimizationResult
from stations.optimize.solver_output import captured_solver_output

IPOPT_OPTIONS = {
    "print_level": 0,
    "sb": "yes",
    "tol": 1e-10,
    "constr_viol_tol": 1e-9,  # scaled by T: ~1e-7 s for a one-minute station
    "max_iter": 3000,
}


def build_timing(
    station: Station,
    zone_orders: Mapping[str, Sequence[str]],
    deadline_s: float | None = None,
    time_limit_s: float | None = None,
) -> EnergyProblem:
    """Stage 1: the NLP for fixed zone orders (raises InfeasibleError if t_d is too short).

    ``time_limit_s`` is IPOPT's wall-time limit (``max_wall_time``); None: no limit."""
    deadline = station.deadline_s if deadline_s is None else float(deadline_s)
    _check_orders_meet_deadline(station, zone_orders, deadline)
    n = len(station.operations)
    arcs = station.arcs(zone_orders)
    dur = station.expected_durations_s()
    es = earliest_starts(topological_order(n, arcs), predecessor_lists(n, arcs), dur)
    start_guess = dict(zip(station.operation_ids, map(float, es), strict=True))
    problem = build_energy_problem(station, deadline, zone_orders, start_guess)
    options = dict(IPOPT_OPTIONS)
    if time_limit_s is not None:
        options["max_wall_time"] = float(time_limit_s)
    problem.opti.solver("ipopt", {"print_time": False}, options)
    return problem


def solve_timing(
    station: Station,
    zone_orders: Mapping[str, Sequence[str]] | None = None,
    deadline_s: float | None = None,
    time_limit_s: float | None = None,
) -> OptimizationResult:
    """Minimise Σ g_i(d_i) for fixed zone orders under the deadline.

    Args:
        station: the station.
        zone_orders: per zone its block keys in holding order; None takes the orders of the
            fastest schedule (method ``makespan``), which the message says.
        deadline_s: t_d [s]; None takes the station's.
        time_limit_s: IPOPT's wall-time limit [s]; stopped by it, the result is its last
            iterate made feasible (status ``limit``, no dual bound). None: no limit.

    Raises:
        InfeasibleError: the deadline is below the smallest makespan for these orders (the
            message gives it, and the smallest over all orders).
    """
    t0 = time.perf_counter()
    note = ""
    if zone_orders is None:
        fastest = solve_minimum_makespan(station, time_limit_s=time_limit_s)
        zone_orders = dict(fastest.zone_orders)
        note = f"; zone orders of the fastest schedule ({fastest.objective:.6g} s, method makespan)"
    problem = build_timing(station, zone_orders, deadline_s, time_limit_s)
    return solve_timing_problem(problem, t0=t0, note=note)


def solve_timing_problem(
    problem: EnergyProblem, t0: float | None = None, note: str = ""
) -> OptimizationResult:
    """Stage 2: solve a built timing problem with IPOPT."""
    t0 = time.perf_counter() if t0 is None else t0
    with captured_solver_output() as log:
        try:
            sol = problem.opti.solve()
            status_text = problem.opti.stats()["return_status"]
            ok = True
        except RuntimeError:
            sol = problem.opti.debug
            status_text = problem.opti.stats().get("return_status", "solver failure")
            ok = False
    durations, starts = extract_schedule(problem, sol)
    station = problem.station
    limited = not ok and "walltime" in str(status_text).lower()
    if ok or limited:
        # Stopped by the time limit, the last iterate made feasible is a schedule to use:
        # the orders meet t_d at d̲ (checked when building), so restoring always succeeds.
        durations, starts = restore_feasibility(
            station, durations, problem.zone_orders or {}, problem.deadline_s
        )
    energy = station.energy_j(durations)
    bound = min(energy, dual_bound_j(problem, sol)) if ok else float("-inf")
    details = {"solver": "ipopt", "return_status": status_text, "log": log}
    if ok:
        details["deadline_marginal_j_per_s"] = deadline_marginal_j_per_s(problem, sol)
    result = OptimizationResult(
        method="timing",
        status="optimal" if ok else ("limit" if limited else "error"),
        message=(
            f"IPOPT: {status_text}; convex NLP, optimality certified by the Lagrangian dual "
            f"bound{note}"
            if ok
            else f"IPOPT stopped: {status_text}; its last iterate made feasible{note}"
            if limited
            else f"IPOPT failed: {status_text}{note}"
        ),
        objective=energy,
        objective_unit="J",
        bound=bound,
        durations_s=durations,
        starts_s=starts,
        zone_orders={z: tuple(k) for z, k in (problem.zone_orders or {}).items()},
        solve_time_s=time.perf_counter() - t0,
        station=station,
        deadline_s=problem.deadline_s,
        details=details,
        bound_source="Lagrangian dual bound at IPOPT's multipliers (weak duality, fixed orders)"
        if ok
        else "",
    )
    return result


def deadline_marginal_j_per_s(problem: EnergyProblem, solution: Any) -> float:
    """dE*/dt_d [J/s] of a solved fixed-order problem: minus the multipliers of what t_d bounds.

    In the scaled problem (energy / E0, times / T) the deadline sits on the right-hand side of
    three kinds of constraint, each moving by dt_d/T: the sinks' C̃_k ≤ t_d/T, the upper end
    of each start window S̃_i ≤ (t_d − q_i − D_i)/T, and a duration bound d̃_j ≤ t_d/T where
    nothing tighter bounds d_j. With their multipliers ν ≥ 0 (CasADi: Lagrangian f + ν·g; a
    box's upper side has ν > 0), the envelope theorem gives dE*/dt_d = −E0·Σ ν / T: the energy
    one more second of deadline buys (≤ 0). For a convex problem it is exact where the optimal
    active set does not change, and a subgradient (between the one-sided slopes) where it
    does; the tests compare it with differences of cold solves.
    """

    nu = float(np.sum(multipliers(problem, problem.deadline_constraint, solution)))
    nu += float(np.sum(box_upper_multipliers(problem, problem.start_window_constraint, solution)))
    rows = list(problem.deadline_capped_rows)
    if rows:
        upper = box_upper_multipliers(problem, problem.duration_constraint, solution)
        nu += float(np.sum(upper[rows]))
    return -problem.energy_scale_j * nu / problem.time_scale_s


def _check_orders_meet_deadline(
    station: Station, zone_orders: Mapping[str, Sequence[str]], deadline_s: float
) -> None:
    n = len(station.operations)
    # Stated arcs only (no derived forced-block arcs), so a cycle is named by the precedences
    # and zone orders that close it.
    arcs = station.base_arcs + station.zone_arcs(zone_orders)
    try:
        order = topological_order(n, arcs)
    except CycleFound as e:
        names = [station.operation_ids[i] for i in e.cycle]
        raise InfeasibleError(
            "zone_orders: the orders form a cycle " + " -> ".join(names + names[:1])
        ) from None
    dur = station.expected_durations_s()
    fastest_s = float((earliest_starts(order, predecessor_lists(n, arcs), dur) + dur).max())
    if fastest_s > deadline_s * (1 + 1e-9):
        best = solve_minimum_makespan(station, time_limit_s=30.0)
        over_all = (
            f"{best.objective:.6g} s" if best.status == "optimal" else f">= {best.bound:.6g} s"
        )
        raise InfeasibleError(
            f"deadline {deadline_s:.6g} s is below the smallest makespan {fastest_s:.6g} s for "
            f"these zone orders (smallest over all zone orders: {over_all})"
        )


__all__ = [
    "IPOPT_OPTIONS",
    "build_timing",
    "deadline_marginal_j_per_s",
    "solve_timing",
    "solve_timing_problem",
]
