"""Method ``mean``: the mean approximation, a convex MINLP with zone-order binaries (BONMIN).

E_i is replaced by its mean, so D_i = d_i + E[E_i], and the zone orders become binaries with
the tight big-M disjunction of :mod:`stations.optimize.energy_problem` (thesis §3.3, paper A). The
continuous relaxation is convex (convex objective, linear constraints), so BONMIN's B-BB
(NLP-based branch and bound) is exact: when it ends with SUCCESS, the optimum is proven to
within the gap tolerances passed to it, which is what ``bound`` reports.
"""

from __future__ import annotations

import time
from collections.abc import Mapping

from stations.errors import InfeasibleError, SolverSetupError, StationsError
from stations.model.schedule import evaluate_schedule, zone_orders_from_starts
from stations.model.station import Station
from stations.optimize.cpsat import solve_minimum_makespan
from stations.optimize.energy_problem import (
    EnergyProblem,
    build_energy_problem,
    extract_schedule,
    fix_pairs_by_deadline,
    restore_feasibility,
)
from stations.optimize.makespan import TIME_LIMIT_S as MAKESPAN_TIME_LIMIT_S
from stations.optimize.outer import solve_mean_outer
from stations.optimize.result import CHECK_TOLERANCE_S, OptimizationResult
from stations.optimize.solver_output import captured_solver_output

TIME_LIMIT_S = 600.0
"""Default wall-time limit of BONMIN (and of the outer-approximation loop) [s]."""

RELATIVE_GAP = 1e-6
"""BONMIN ``allowable_fraction_gap``: the search stops when (UB − LB)/|UB| is below this."""

OUTER_APPROXIMATION_PAIRS = 16
"""Above this many open zone-order pairs (after those fixed by the deadline) ``solver="auto"``
uses outer approximation (:mod:`stations.optimize.outer`) instead of BONMIN: measured on seeded
8-robot x 40-operation stations (scripts/bench_scale.py), BONMIN takes 2-6 s with 2-7 open
pairs and 26-107 s with 25-28, outer approximation 3-5 s and 15-23 s; below ~16 BONMIN is as
fast and proves a 1e-6 gap."""

OUTER_APPROXIMATION_GAP = 1e-4
"""Relative gap to which ``solver="auto"`` proves a large station by outer approximation."""


def build_mean(
    station: Station,
    deadline_s: float | None = None,
    *,
    time_limit_s: float | None = None,
    relative_gap: float = RELATIVE_GAP,
    fastest: OptimizationResult | None = None,
    initial_starts_s: Mapping[str, float] | None = None,
) -> EnergyProblem:
    """Stage 1: the MINLP; first proves that the deadline can be met at all.

    The exact minimum makespan (method ``makespan``) both settles feasibility and gives
    BONMIN its starting point (zone orders and starts of the fastest schedule).

    Args:
        fastest: the station's minimum-makespan result, when the caller has it already (a
            front solves many deadlines of one station); computed otherwise.
        initial_starts_s: BONMIN's starting starts (and, through them, zone orders), e.g. the
            solution at a neighbouring deadline; default: the fastest schedule's.

    Raises:
        InfeasibleError: the deadline is below the minimum makespan (given in the message).
    """
    deadline = station.deadline_s if deadline_s is None else float(deadline_s)
    time_limit_s = TIME_LIMIT_S if time_limit_s is None else float(time_limit_s)
    if fastest is None:
        fastest = solve_minimum_makespan(
            station, time_limit_s=min(MAKESPAN_TIME_LIMIT_S, time_limit_s)
        )
    if fastest.bound > deadline * (1 + 1e-9):
        what = "minimum" if fastest.status == "optimal" else "proven lower bound on the"
        raise InfeasibleError(
            f"deadline {deadline:.6g} s is below the {what} makespan {fastest.bound:.6g} s "
            "(every operation at d_min_s)"
        )
    start = fastest.starts_s if initial_starts_s is None else initial_starts_s
    problem = build_energy_problem(station, deadline, None, dict(start))
    problem.minlp = (_discrete_mask(problem), bonmin_options(time_limit_s, relative_gap))
    problem.opti.solver(
        "bonmin", {"discrete": problem.minlp[0], "print_time": False}, problem.minlp[1]
    )
    return problem


def solve_bonmin(opti, minlp: tuple[list[bool], dict]) -> tuple[object, bool, dict, str]:
    """``opti.solve()`` of a problem set up for BONMIN with ``minlp`` = (discrete mask,
    options): (the solution, or the debug view where it failed; solved; the solver's stats;
    a note, empty unless the retry below ran).

    Where BONMIN fails without a status (an uncaught error inside B-BB, after which CasADi has
    no stats), it runs once more with ``warm_start`` "none": every node's NLP from the
    problem's initial point instead of its parent's optimum (measured: a two-UR5 cell's
    peak-capped MINLP that failed so at node 30 warm solved cold). Failing again, it raises.

    Raises:
        SolverSetupError: BONMIN failed twice without a status.
    """
    failures = []
    for attempt in (minlp[1], {**minlp[1], "warm_start": "none"}):
        if failures:
            opti.solver("bonmin", {"discrete": minlp[0], "print_time": False}, attempt)
        try:
            sol, ok = opti.solve(), True
        except RuntimeError as e:
            sol, ok = opti.debug, False
            failure = (str(e).strip().splitlines() or ["?"])[-1]
        try:
            stats = opti.stats()
        except RuntimeError:  # no status: BONMIN itself failed
            failures.append(failure)
            continue
        note = ""
        if failures:
            note = f"BONMIN failed without a status ({failures[0]}); solved again cold"
        return sol, ok, stats, note
    raise SolverSetupError(f"BONMIN failed without a status, warm and cold: {failures[-1]}")


def bonmin_options(time_limit_s: float, relative_gap: float = RELATIVE_GAP) -> dict:
    """BONMIN's options for a convex MINLP of this package (B-BB, proven to ``relative_gap``)."""
    return {
        "algorithm": "B-BB",
        "allowable_fraction_gap": relative_gap,
        "allowable_gap": 1e-12,
        "time_limit": float(time_limit_s),
        # IPOPT at every node: tight enough that the schedule meets the evaluator's 1e-6 s.
        "tol": 1e-9,
        "constr_viol_tol": 1e-9,
        "warm_start": "optimum",  # measured 1.5 s vs 2.3 s on the bench station
        "bb_log_level": 0,
        "nlp_log_level": 0,
        "print_level": 0,
    }


def _discrete_mask(problem: EnergyProblem) -> list[bool]:
    # Opti stacks decision variables in creation order: starts, durations, then one y per pair.
    n_timed = 0 if problem.durations is None else problem.durations.numel()
    n_cont = problem.starts.numel() + n_timed
    mask = [False] * n_cont + [True] * len(problem.binaries)
    if len(mask) != problem.opti.nx:
        raise SolverSetupError(
            f"mean: discrete mask of {len(mask)} entries for {problem.opti.nx} Opti variables "
            "(expected starts, durations, then one binary per free pair)"
        )
    return mask


def solve_mean(
    station: Station,
    deadline_s: float | None = None,
    *,
    time_limit_s: float | None = None,
    relative_gap: float = RELATIVE_GAP,
    fastest: OptimizationResult | None = None,
    initial_starts_s: Mapping[str, float] | None = None,
    solver: str = "auto",
) -> OptimizationResult:
    """Energy-optimal durations and zone orders under the mean approximation.

    Args:
        station: the station.
        deadline_s: t_d [s]; None takes the station's.
        time_limit_s: BONMIN's time limit [s] (None: :data:`TIME_LIMIT_S`); when hit the
            status is ``limit``.
        relative_gap: BONMIN's allowable fraction gap.
        fastest, initial_starts_s: see :func:`build_mean`.
        solver: ``"bonmin"`` (B-BB, proves ``relative_gap``), ``"outer"`` (outer
            approximation, proves :data:`OUTER_APPROXIMATION_GAP`) or ``"auto"``: outer
            approximation above :data:`OUTER_APPROXIMATION_PAIRS` open pairs, else BONMIN.

    Raises:
        InfeasibleError: the deadline is below the minimum makespan.
    """
    if solver not in ("auto", "bonmin", "outer"):
        raise StationsError(f"solver: {solver!r} is not one of auto, bonmin, outer")
    deadline = station.deadline_s if deadline_s is None else float(deadline_s)
    if solver == "auto":
        open_pairs = fix_pairs_by_deadline(station, deadline)[1]
        solver = "outer" if len(open_pairs) > OUTER_APPROXIMATION_PAIRS else "bonmin"
    if solver == "outer":
        return solve_mean_outer(
            station,
            deadline,
            time_limit_s=TIME_LIMIT_S if time_limit_s is None else time_limit_s,
            relative_gap=OUTER_APPROXIMATION_GAP,
            fastest=fastest,
        )
    t0 = time.perf_counter()
    problem = build_mean(
        station,
        deadline_s,
        time_limit_s=time_limit_s,
        relative_gap=relative_gap,
        fastest=fastest,
        initial_starts_s=initial_starts_s,
    )
    return solve_mean_problem(problem, relative_gap=relative_gap, t0=t0)


def solve_mean_problem(
    problem: EnergyProblem, *, relative_gap: float = RELATIVE_GAP, t0: float | None = None
) -> OptimizationResult:
    """Stage 2: run BONMIN on a built mean problem."""
    t0 = time.perf_counter() if t0 is None else t0
    t_solve = time.perf_counter()
    with captured_solver_output() as log:
        sol, ok, stats, note = solve_bonmin(problem.opti, problem.minlp)
    status_text = str(stats.get("return_status", "unknown"))
    station = problem.station
    if not ok and status_text in ("INFEASIBLE", "Infeasible_Problem_Detected"):
        raise InfeasibleError(f"mean: BONMIN reports the problem infeasible ({status_text})")
    durations, starts = extract_schedule(problem, sol)
    zone_orders = zone_orders_from_starts(station, starts)
    # A result stopped at BONMIN's limit is restored too: its durations and starts are printed
    # and checked with the same tolerance as an optimal one.
    durations, starts = restore_feasibility(station, durations, zone_orders, problem.deadline_s)
    energy = station.energy_j(durations)
    if ok:
        status = "optimal"
        # B-BB on a convex MINLP stops only when UB − LB ≤ gap·|UB| (or ≤ allowable_gap), UB
        # being BONMIN's own objective (at its tolerances), not the restored schedule's.
        solver_energy = float(sol.value(problem.opti.f)) * problem.energy_scale_j
        bound = min(energy, solver_energy - relative_gap * abs(solver_energy) - 1e-12)
        message = (
            f"BONMIN B-BB: {status_text}; convex MINLP proven optimal within relative gap "
            f"{relative_gap:g} ({len(problem.binaries)} zone-order binaries; "
            f"{len(station.free_block_pairs) - len(problem.binaries)} pairs fixed by the deadline)"
        )
    else:
        status = "limit" if "LIMIT" in status_text.upper() else "error"
        bound = float("-inf")
        message = f"BONMIN B-BB: {status_text}; no optimality proof"
        if status == "limit" and not evaluate_schedule(
            station, durations, zone_orders, starts, deadline_s=problem.deadline_s,
            tolerance_s=CHECK_TOLERANCE_S,
        ).ok:  # fmt: skip
            # "limit" promises a feasible schedule; stopped before one was found, it is none
            status = "error"
            message += " and no feasible schedule found before the limit"
    if note:
        message += f" ({note})"
    return OptimizationResult(
        method="mean",
        status=status,
        message=message,
        objective=energy,
        objective_unit="J",
        bound=bound,
        durations_s=durations,
        starts_s=starts,
        zone_orders=zone_orders,
        solve_time_s=time.perf_counter() - t0,
        station=station,
        deadline_s=problem.deadline_s,
        details={
            "solver": "bonmin",
            "return_status": status_text,
            "binaries": len(problem.binaries),
            "free_pairs": len(station.free_block_pairs),
            "bonmin_time_s": time.perf_counter() - t_solve,
            "big_m_s": list(problem.big_m_s),
            "log": log,
        },
        bound_source=f"BONMIN B-BB on the convex MINLP: its objective less the gap {relative_gap:g}"
        if ok
        else "",
    )
