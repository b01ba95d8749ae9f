"""The shrinking-horizon timing problem the online controller re-solves (Paper D, thesis §5.2).

At a re-solve instant t_k every operation is *done*, *running* (started at S_i, not finished)
or *pending*. With the operation order fixed (robot order, precedences, zone orders), the
remaining problem is a continuous NLP over the durations d_i of the pending timed operations,
a version of Optimization Problem 2 with Paper B's chance constraint:

    min_{d, w}  Σ_i g_i(d_i) / E0 + K·w                                  (5.2)
    s.t.        Σ_{ℓ ∈ L, ℓ not done} log Φ((t_d + w − μ_ℓ)/σ_ℓ) ≥ log γ    (3.5), product form
                d̲_i ≤ d_i ≤ d̄_i (pending),  d_i fixed (done, running),   w ≥ 0     (5.8–5.9)

where μ_ℓ, σ_ℓ² are the completion moments of Paper B's normal approximation
(:func:`stations.chance.normal_moments.normal_moments`, Clark's max with independent
duplicates) on the station's DAG with one node added: "now", of duration t_k, a predecessor
of every operation, so that nothing pending starts before t_k. The durations fed to it are

    pending:  mean d_i + E[E_i],            variance Var[E_i],
    running:  mean E[D_i − τ | D_i > τ],    variance Var[D_i − τ | D_i > τ], τ = t_k − S_i
              (truncated normal, :mod:`stations.online.conditional`; thesis μ_{i_k|t_k}),
    done:     mean 0, variance 0            (its completion ≤ t_k is then "now", exactly what
                                             its successors wait for).

w [s] is the slack of (5.6): it moves the deadline only when no durations can meet γ any more
(K = SLACK_PENALTY is far above any marginal energy per second, so w > 0 only then), so a
re-solve late in a bad cycle still returns the fastest plan instead of failing.

The CasADi function is built once per station, orders, γ and t_d, with the state as its
parameter vector; each re-solve is one IPOPT call warm-started from the previous solution.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import casadi
import numpy as np

from stations.chance.normal import (
    THETA_FLOOR_S,
    log_meet_probability,
    quantile_factor,
    station_variances_s2,
)
from stations.chance.normal_moments import normal_moments
from stations.errors import StationsError
from stations.model.graph import PrecedenceGraph, graph_of
from stations.online.conditional import remaining_moments

if TYPE_CHECKING:
    from stations.model.station import Station

#: K of (5.2) per second of slack, in units of E0 (the energy at d = d̲). Estimated: the
#: marginal saving of a second of deadline is ~1–3 % of E0 (thesis §4.2, 2–3 %/s), so K = 10³
#: is 3·10⁴ times any multiplier the deadline can have; w > 0 only when γ cannot be met.
SLACK_PENALTY = 1e3

#: IPOPT statuses after which a plan is used; anything else keeps the previous plan.
ACCEPTED_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

#: IPOPT settings of every re-solve. tol 1e-7 on an objective of order 1 (energy / E0) is
#: 0.1 J on a 100 kJ station; the warm-start pushes keep the previous point nearly as it was.
IPOPT_OPTIONS = {
    "print_level": 0,
    "sb": "yes",
    "tol": 1e-7,
    "acceptable_tol": 1e-5,
    "max_iter": 200,
    "mu_strategy": "adaptive",
}
#: Measured on station B1 (80 operations, 17 re-solves along one cycle): 11.6 ms and 3–6
#: iterations per warm re-solve with mu_init 1e-8 and the monotone barrier update, against
#: 18 ms with the adaptive update and 50 ms with a limited-memory Hessian.
WARM_START_OPTIONS = {
    "mu_init": 1e-8,
    "mu_strategy": "monotone",
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-9,
    "warm_start_bound_frac": 1e-9,
    "warm_start_slack_bound_push": 1e-9,
    "warm_start_slack_bound_frac": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
}


@dataclass(frozen=True)
class ExecutionState:
    """What the controller knows at t_k.

    Attributes:
        time_s: t_k [s] since the cycle started.
        started_s: S_i of every operation that has started, by index [s].
        finished_s: C_i of every operation that has finished, by index [s].
        planned_s: d_i in force for every operation [s]. Shape (n,).
    """

    time_s: float
    started_s: Mapping[int, float]
    finished_s: Mapping[int, float]
    planned_s: np.ndarray


@dataclass
class RemainingProblem:
    """The built shrinking-horizon problem of one station (solve with :func:`solve_remaining`).

    Attributes:
        station: the station.
        zone_orders: the fixed zone orders.
        gamma: γ; deadline_s: t_d [s].
        graph: the station's DAG plus the node "now" (index n, a predecessor of every op).
        timed: indices of the operations with a signature (the variables d, in this order).
        energy_scale_j: E0 = Σ g_i(d̲_i) [J].
        solver: the CasADi nlpsol (x = [d_timed, w], p = [t_k, mean(n), var(n), pending(n),
            sink weights]), cold start, no time limit.
        warm_solver: the same problem with IPOPT's warm-start options and the time budget.
        lower_s, upper_s: duration bounds of the timed operations [s].
    """

    station: Station
    zone_orders: dict[str, tuple[str, ...]]
    gamma: float
    deadline_s: float
    graph: PrecedenceGraph
    timed: tuple[int, ...]
    energy_scale_j: float
    solver: Any = field(repr=False)
    warm_solver: Any = field(repr=False)
    lower_s: np.ndarray = field(repr=False)
    upper_s: np.ndarray = field(repr=False)
    sinks: tuple[int, ...] = ()
    variances_s2: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    mean_extra_s: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))

    def __str__(self) -> str:
        return (
            f"RemainingProblem({self.station.name!r}: {len(self.station.operations)} operations, "
            f"{len(self.timed)} timed, gamma = {self.gamma}, t_d = {self.deadline_s:g} s)"
        )


def build_remaining_problem(
    station: Station,
    zone_orders: Mapping[str, Sequence[str]],
    gamma: float | None = None,
    deadline_s: float | None = None,
    solve_budget_s: float | None = None,
) -> RemainingProblem:
    """Build the parametric remaining problem once (stages as in the CasADi examples).

    Args:
        station: operations with signatures and stochastic parts.
        zone_orders: the fixed order of every zone's blocks.
        gamma: γ (default ``station.gamma``), in (0, 1).
        deadline_s: t_d [s] (default ``station.deadline_s``).
        solve_budget_s: IPOPT's wall-time limit per warm re-solve [s] (None: no limit).
    """
    gamma = station.gamma if gamma is None else float(gamma)
    quantile_factor(gamma)  # validates 0 < γ < 1
    t_d = station.deadline_s if deadline_s is None else float(deadline_s)
    base = graph_of(station, zone_orders)
    ops = station.operations
    n = len(ops)
    now = n
    graph = PrecedenceGraph(
        tuple(tuple(ps) + (now,) for ps in base.predecessors) + ((),),
        base.names + ("now",),
    )
    timed = tuple(k for k, op in enumerate(ops) if op.is_timed)
    lower = np.array([ops[k].d_min_s for k in timed])
    upper = np.array([min(ops[k].upper_duration_s, t_d) for k in timed])
    energy_scale = max(sum(ops[k].energy_j(ops[k].d_min_s) for k in timed), 1.0)

    # --- variables: d of the timed operations [s] (order 1 already), slack w [s].
    d = casadi.SX.sym("d", len(timed))
    w = casadi.SX.sym("w")
    # --- parameters: the execution state.
    t_k = casadi.SX.sym("t_k")
    mean_fixed = casadi.SX.sym("mean_fixed", n)  # E[E_i] (pending), E[remaining] (running), 0
    var = casadi.SX.sym("var", n)
    pending = casadi.SX.sym("pending", n)  # 1: d_i still to be chosen
    sink_weight = casadi.SX.sym("sink_weight", len(base.sinks))  # 0 once the sink is done
    position = {k: j for j, k in enumerate(timed)}
    means: list[Any] = []
    for i in range(n):
        m = mean_fixed[i]
        if i in position:
            m = m + pending[i] * d[position[i]]
        else:
            m = m + pending[i] * ops[i].d_min_s
        means.append(m)
    means.append(t_k)
    variances = [var[i] for i in range(n)] + [0.0]

    # --- objective: the cycle's move energy (3.1) in units of E0, plus the slack's price.
    energy = 0
    for j, k in enumerate(timed):
        energy = energy + ops[k].signature.energy_j(d[j], exp=casadi.exp)
    objective = energy / energy_scale + SLACK_PENALTY * w

    # --- constraint: P(T ≤ t_d + w | state) ≥ γ in the product form of Paper B (3.5).
    mom = normal_moments(graph, means, variances, THETA_FLOOR_S)
    log_p = 0
    for j, k in enumerate(base.sinks):
        log_p = log_p + sink_weight[j] * log_meet_probability(
            mom.completion_mean_s[k], mom.completion_var_s2[k], t_d + w
        )
    nlp = {
        "x": casadi.vertcat(d, w),
        "p": casadi.vertcat(t_k, mean_fixed, var, pending, sink_weight),
        "f": objective,
        "g": log_p - math.log(gamma),
    }
    # The cold solver (the plan at t = 0, before the cycle runs) has no time limit; the warm
    # re-solves during the cycle have the budget.
    solver = casadi.nlpsol(
        "remaining", "ipopt", nlp, {"print_time": False, "ipopt": dict(IPOPT_OPTIONS)}
    )
    warm_ipopt = {**IPOPT_OPTIONS, **WARM_START_OPTIONS}
    if solve_budget_s is not None:
        warm_ipopt["max_wall_time"] = float(solve_budget_s)
    warm = casadi.nlpsol("remaining_warm", "ipopt", nlp, {"print_time": False, "ipopt": warm_ipopt})
    return RemainingProblem(
        station=station,
        zone_orders={z: tuple(v) for z, v in zone_orders.items()},
        gamma=gamma,
        deadline_s=t_d,
        graph=graph,
        timed=timed,
        energy_scale_j=energy_scale,
        solver=solver,
        warm_solver=warm,
        lower_s=lower,
        upper_s=upper,
        sinks=base.sinks,
        variances_s2=station_variances_s2(station),
        mean_extra_s=np.array([op.mean_extra_s for op in ops]),
    )


@dataclass(frozen=True)
class RemainingSolution:
    """Outcome of one re-solve.

    Attributes:
        status: IPOPT's return status (``"nothing_to_time"`` when no timed op is pending).
        success: the status is one of ACCEPTED_STATUSES; otherwise ``durations_s`` is the
            plan the solve was given, unchanged.
        durations_s: d_i of every operation [s]. Shape (n,).
        slack_s: w [s] (> 0: γ could not be met; the plan is the fastest that IPOPT found).
        energy_j: Σ g_i(d_i) of ``durations_s`` [J].
        solve_time_s: wall time of the IPOPT call [s].
        iterations: IPOPT iterations.
        warm: the solve was warm-started.
    """

    status: str
    success: bool
    durations_s: np.ndarray
    slack_s: float
    energy_j: float
    solve_time_s: float
    iterations: int
    warm: bool
    multipliers: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)


def state_parameters(problem: RemainingProblem, state: ExecutionState) -> np.ndarray:
    """The parameter vector p of :func:`build_remaining_problem` for one state."""
    n = len(problem.station.operations)
    mean_fixed = problem.mean_extra_s.copy()
    var = problem.variances_s2.copy()
    pending = np.ones(n)
    for i, s in state.started_s.items():
        pending[i] = 0.0
        if i in state.finished_s:
            mean_fixed[i], var[i] = 0.0, 0.0
            continue
        mean_d = float(state.planned_s[i]) + problem.mean_extra_s[i]
        rem = remaining_moments(mean_d, float(problem.variances_s2[i]), max(state.time_s - s, 0.0))
        mean_fixed[i], var[i] = rem.mean_s, rem.variance_s2
    sink_weight = np.array([0.0 if k in state.finished_s else 1.0 for k in problem.sinks])
    return np.concatenate([[state.time_s], mean_fixed, var, pending, sink_weight])


def solve_remaining(
    problem: RemainingProblem,
    state: ExecutionState,
    previous: RemainingSolution | None = None,
) -> RemainingSolution:
    """Re-solve the remaining problem at ``state``; warm-started from ``previous`` if given.

    A solve that IPOPT does not finish with an accepted status (time budget, iteration limit,
    numerical trouble) returns ``success=False`` and the state's plan unchanged.
    """
    station = problem.station
    planned = np.asarray(state.planned_s, dtype=float)
    if planned.shape != (len(station.operations),):
        raise StationsError(
            f"solve_remaining: planned_s has shape {planned.shape} "
            f"(need ({len(station.operations)},))"
        )
    started = state.started_s
    lbx = np.append(problem.lower_s, 0.0)
    ubx = np.append(problem.upper_s, math.inf)
    free = [j for j, k in enumerate(problem.timed) if k not in started]
    for j, k in enumerate(problem.timed):
        if k in started:  # its duration was handed to the robot: fixed
            lbx[j] = ubx[j] = planned[k]
    if not free:
        return RemainingSolution(
            "nothing_to_time",
            True,
            planned.copy(),
            0.0,
            station_energy(problem, planned),
            0.0,
            0,
            False,
        )
    x0 = np.append(np.clip(planned[list(problem.timed)], lbx[:-1], ubx[:-1]), 0.0)
    args: dict[str, Any] = {"p": state_parameters(problem, state), "lbg": 0.0, "ubg": math.inf}
    solver = problem.solver
    warm = previous is not None and previous.multipliers is not None
    if warm:
        solver = problem.warm_solver
        lam_x, lam_g = previous.multipliers
        args["lam_x0"], args["lam_g0"] = lam_x, lam_g
    t0 = time.perf_counter()
    out = solver(x0=x0, lbx=lbx, ubx=ubx, **args)
    elapsed = time.perf_counter() - t0
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    iterations = int(stats.get("iter_count", 0))
    if status not in ACCEPTED_STATUSES:
        return RemainingSolution(
            status,
            False,
            planned.copy(),
            0.0,
            station_energy(problem, planned),
            elapsed,
            iterations,
            warm,
        )
    x = np.asarray(out["x"], dtype=float).ravel()
    durations = planned.copy()
    for j, k in enumerate(problem.timed):
        if k not in started:
            # IPOPT may overshoot a bound by its tolerance; the robot gets a value inside
            durations[k] = float(np.clip(x[j], lbx[j], ubx[j]))
    multipliers = (
        np.asarray(out["lam_x"], dtype=float).ravel(),
        np.asarray(out["lam_g"], dtype=float).ravel(),
    )
    return RemainingSolution(
        status,
        True,
        durations,
        max(float(x[-1]), 0.0),
        station_energy(problem, durations),
        elapsed,
        iterations,
        warm,
        multipliers,
    )


def station_energy(problem: RemainingProblem, durations_s: np.ndarray) -> float:
    """Σ g_i(d_i) [J] of a plan given as an array by operation index."""
    ops = problem.station.operations
    return float(sum(ops[k].energy_j(float(durations_s[k])) for k in problem.timed))
