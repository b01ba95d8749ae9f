"""Method ``mean`` on large stations: outer approximation with a MILP master (issue 18, "Scale").

The mean problem (:mod:`stations.optimize.mean`) is a convex MINLP: zone-order binaries, linear
time constraints, a separable convex objective Σ g_i(d_i). Outer approximation (Duran and
Grossmann 1986; the "OA" of BONMIN) splits it in two:

* **Master (a relaxation).** Each g_i is replaced by the maximum of its tangents at points
  collected so far, e_i ≥ g_i(d̂) + g_i'(d̂)(d_i − d̂). Tangents of a convex function lie below
  it, so the master — a MILP over the same binaries, big-M disjunctions, windows and deadline
  as the MINLP — has an optimum ≤ the MINLP's, and HiGHS's dual bound on it is a valid lower
  bound on the station's minimum energy.
* **Subproblem (feasible).** The master's zone orders, timed exactly by the convex NLP of
  method ``timing`` (IPOPT, with its dual-bound certificate), give a feasible schedule: an
  upper bound.

**Warm start.** Before the first master, the zone orders of the minimum makespan
(:func:`stations.optimize.cpsat.minimum_makespan_orders`: the branch and bound, CP-SAT where it
stalls) are timed the same way: a feasible schedule, so a loop cut short by its time limit
still returns one, and the tangents at its durations shape the first master.

Tangents at the master's and the subproblem's durations are added and the loop repeats until
(UB − LB) ≤ gap·UB or the time limit; either way the result carries both bounds. OA is finite
for a convex MINLP (an order once timed cannot be the master's optimum again with a lower
value than its NLP optimum), and each round costs one MILP and one NLP instead of BONMIN's tree
of NLPs — which is why it wins on stations with many open pairs (scripts/bench_scale.py).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import coo_matrix

from stations.errors import InfeasibleError
from stations.model.schedule import zone_orders_from_starts
from stations.model.station import Station
from stations.optimize.cpsat import minimum_makespan_orders
from stations.optimize.energy_problem import fix_pairs_by_deadline, pair_big_m_s
from stations.optimize.relaxation import energy_minimising_duration_s
from stations.optimize.result import OptimizationResult
from stations.optimize.solver_output import captured_solver_output
from stations.optimize.timing import solve_timing

#: Relative gap at which the loop stops (issue 18: "proven to 1 %").
RELATIVE_GAP = 1e-2
#: Tangent points per operation before the first master: d̲, d̄ and 3 between, and d*. Chosen,
#: not measured: the loop adds tangents where the master and the timing sit, so more initial
#: points only enlarge the first MILP; fewer leave its first zone orders a coarse guess.
INITIAL_TANGENTS = 5
#: Share of the time limit the warm start's minimum-makespan search may take. Chosen: the
#: branch and bound proves the seeded 8 x 40 stations in well under this (<= 0.1 s of 120 s),
#: and where it stalls CP-SAT's best orders after a tenth of the budget are a good start.
WARM_START_SHARE = 0.1


class _Master:
    """The MILP of the module docstring, its rows kept to add tangents to."""

    def __init__(self, station: Station, deadline_s: float) -> None:
        ops = station.operations
        self.station, self.T = station, float(deadline_s)
        n = len(ops)
        self.timed = [k for k, op in enumerate(ops) if op.is_timed]
        m = len(self.timed)
        zone_arcs, self.pairs, head, tail = fix_pairs_by_deadline(station, self.T)
        d_min = np.array([op.d_min_s for op in ops])
        mu = np.array([op.mean_extra_s for op in ops])
        latest = self.T - tail - d_min - mu
        if np.any(head > latest + 1e-9 * self.T):
            raise InfeasibleError(
                f"deadline {self.T:.6g} s is below the minimum makespan at fastest durations"
            )
        self.n, self.m, self.p = n, m, len(self.pairs)
        # x = [S (n), d (m), e (m), y (p)]
        self.position = {k: j for j, k in enumerate(self.timed)}
        self.col_d = {k: n + j for j, k in enumerate(self.timed)}
        self.col_e = {k: n + m + j for j, k in enumerate(self.timed)}
        const = d_min + mu  # D_k of an untimed operation; mu only for a timed one
        for k in self.timed:
            const[k] = mu[k]
        rows, cols, vals, lo, hi = [], [], [], [], []
        r = 0

        def entry(col: int, value: float) -> None:
            rows.append(r)
            cols.append(col)
            vals.append(value)

        def completion(k: int, sign: float) -> float:
            """Add sign·C_k's variable part to row r; return sign·its constant."""
            entry(k, sign)
            if k in self.col_d:
                entry(self.col_d[k], sign)
            return sign * const[k]

        for u, v in station.arcs(extra=zone_arcs):  # S_v − C_u ≥ 0
            entry(v, 1.0)
            c = completion(u, -1.0)
            lo.append(-c)
            hi.append(math.inf)
            r += 1
        for k in range(n):  # C_k ≤ t_d for the sinks
            if not station.base_successors[k]:
                c = completion(k, 1.0)
                lo.append(-math.inf)
                hi.append(self.T - c)
                r += 1
        idx = station.index
        for q, (a, b) in enumerate(self.pairs):
            fa, la = idx(a.operation_ids[0]), idx(a.operation_ids[-1])
            fb, lb = idx(b.operation_ids[0]), idx(b.operation_ids[-1])
            m_ab, m_ba = pair_big_m_s(head, tail, self.T, (fa, la), (fb, lb))
            y = n + 2 * m + q
            # y = 1 (a first): S_fb − C_la + M_ab·(1 − y) ≥ 0
            entry(fb, 1.0)
            c = completion(la, -1.0)
            entry(y, -m_ab)
            lo.append(-c - m_ab)
            hi.append(math.inf)
            r += 1
            # y = 0 (b first): S_fa − C_lb + M_ba·y ≥ 0
            entry(fa, 1.0)
            c = completion(lb, -1.0)
            entry(y, m_ba)
            lo.append(-c)
            hi.append(math.inf)
            r += 1
        self.rows, self.cols, self.vals, self.lo, self.hi, self.r = rows, cols, vals, lo, hi, r
        upper = np.array([min(ops[k].upper_duration_s, self.T) for k in self.timed])
        self.d_lo, self.d_hi = d_min[self.timed], upper
        minimisers = [
            energy_minimising_duration_s(ops[k], upper[j]) for j, k in enumerate(self.timed)
        ]
        floor = np.array([ops[k].energy_j(d) for k, d in zip(self.timed, minimisers, strict=True)])
        self.bounds = Bounds(
            np.concatenate([head, self.d_lo, floor, np.zeros(self.p)]),
            np.concatenate([np.maximum(latest, head), upper, np.full(m, np.inf), np.ones(self.p)]),
        )
        self.cost = np.concatenate([np.zeros(n + m), np.ones(m), np.zeros(self.p)])
        self.integrality = np.concatenate([np.zeros(n + 2 * m), np.ones(self.p)])
        self.tangent_points: list[set[float]] = [set() for _ in self.timed]
        for j in range(m):
            for d in np.linspace(self.d_lo[j], self.d_hi[j], INITIAL_TANGENTS):
                self.add_tangent(j, float(d))
            self.add_tangent(j, minimisers[j])

    def add_tangent(self, j: int, d: float) -> bool:
        """e_j ≥ g(d̂) + g'(d̂)(d_j − d̂); False if d̂ (to 1 µs) has one already."""
        d = float(np.clip(d, self.d_lo[j], self.d_hi[j]))
        key = round(d, 6)
        if key in self.tangent_points[j]:
            return False
        self.tangent_points[j].add(key)
        op = self.station.operations[self.timed[j]]
        g, slope = op.energy_j(d), float(op.signature.denergy_dd(d))
        k = self.timed[j]
        self.rows += [self.r, self.r]
        self.cols += [self.col_e[k], self.col_d[k]]
        self.vals += [1.0, -slope]
        self.lo.append(g - slope * d)
        self.hi.append(math.inf)
        self.r += 1
        return True

    def add_tangents(self, durations: Mapping[int, float]) -> int:
        """Tangents at operation k's duration, for every k given; the number added."""
        return sum(self.add_tangent(self.position[k], d) for k, d in durations.items())

    def solve(self, time_limit_s: float, gap: float) -> tuple[float, np.ndarray | None, bool]:
        """(dual bound [J], x or None, solved to ``gap``) of the master within the limit."""
        a = coo_matrix((self.vals, (self.rows, self.cols)), shape=(self.r, len(self.cost)))
        with captured_solver_output():  # HiGHS writes debug lines to fd 1 even with disp off
            res = self._milp(a, time_limit_s, gap)
        bound = getattr(res, "mip_dual_bound", None)
        if bound is None or not math.isfinite(bound):
            bound = res.fun if res.status == 0 else -math.inf
        return float(bound), (res.x if res.x is not None else None), res.status == 0

    def _milp(self, a: coo_matrix, time_limit_s: float, gap: float):
        return milp(
            self.cost,
            constraints=LinearConstraint(a.tocsr(), np.array(self.lo), np.array(self.hi)),
            integrality=self.integrality,
            bounds=self.bounds,
            options={"time_limit": max(time_limit_s, 1e-3), "mip_rel_gap": gap, "disp": False},
        )


def _order_key(orders: Mapping[str, tuple[str, ...]]) -> tuple:
    """A hashable key of zone orders."""
    return tuple(sorted((z, tuple(v)) for z, v in orders.items()))


def solve_mean_outer(
    station: Station,
    deadline_s: float | None = None,
    *,
    time_limit_s: float = 600.0,
    relative_gap: float = RELATIVE_GAP,
    fastest: OptimizationResult | None = None,
) -> OptimizationResult:
    """Method ``mean`` by outer approximation (module docstring).

    Args:
        station: the station.
        deadline_s: t_d [s]; None takes the station's.
        time_limit_s: wall-time limit of the whole loop [s]; when hit the status is ``limit``
            and the result the best schedule found, with the master's bound.
        relative_gap: stop when (UB − LB) ≤ relative_gap·UB.
        fastest: the station's minimum-makespan result, when the caller has it already (the
            warm start's zone orders; default: :func:`minimum_makespan_orders`).

    Raises:
        InfeasibleError: the deadline is below the minimum makespan.
    """
    t0 = time.perf_counter()
    deadline = station.deadline_s if deadline_s is None else float(deadline_s)
    master = _Master(station, deadline)
    best: OptimizationResult | None = None
    lower, rounds, timed_orders = -math.inf, 0, {}
    proven = False
    orders = (
        minimum_makespan_orders(station, time_limit_s=WARM_START_SHARE * time_limit_s)
        if fastest is None
        else {z: tuple(k) for z, k in fastest.zone_orders.items()}
    )
    try:
        best = solve_timing(station, orders, deadline)
    except InfeasibleError:  # these orders miss the deadline: the masters will find others
        pass
    else:
        timed_orders[_order_key(orders)] = best
        if best.status != "optimal":
            best = None
        else:
            master.add_tangents(
                {k: best.durations_s[station.operations[k].id] for k in master.timed}
            )
    while True:
        left = time_limit_s - (time.perf_counter() - t0)
        if left <= 0:
            break
        rounds += 1
        # The master needs no more accuracy than the loop's own stopping gap: a quarter of it.
        bound, x, master_done = master.solve(left, relative_gap / 4)
        lower = max(lower, bound)  # HiGHS's dual bound holds even when stopped early
        if x is None:
            break
        starts = {op.id: float(x[k]) for k, op in enumerate(station.operations)}
        orders = zone_orders_from_starts(station, starts)
        key = _order_key(orders)
        if key not in timed_orders:
            result = solve_timing(station, orders, deadline)
            timed_orders[key] = result
            if result.status == "optimal" and (best is None or result.objective < best.objective):
                best = result
        upper = math.inf if best is None else best.objective
        if master_done and upper - lower <= relative_gap * abs(upper):
            proven = True
            break
        # Tangents where the master sits (Kelley) and where the best timing sits (OA).
        added = master.add_tangents({k: float(x[master.col_d[k]]) for k in master.timed})
        if best is not None:
            added += master.add_tangents(
                {k: best.durations_s[station.operations[k].id] for k in master.timed}
            )
        if added == 0 and master_done:  # nothing new to learn: the bound is as tight as OA gets
            proven = upper - lower <= relative_gap * abs(upper)
            break
    if best is None:
        raise InfeasibleError(f"mean (outer approximation): no schedule within {time_limit_s} s")
    gap_text = f"bound {lower:.6g} J, gap {max(0.0, best.objective - lower) / best.objective:.2%}"
    return OptimizationResult(
        method="mean",
        status="optimal" if proven else "limit",
        message=f"outer approximation: {rounds} rounds, {len(timed_orders)} zone orders timed; "
        + gap_text
        + ("" if proven else " (time limit)"),
        objective=best.objective,
        objective_unit="J",
        bound=min(lower, best.objective),
        durations_s=best.durations_s,
        starts_s=best.starts_s,
        zone_orders=best.zone_orders,
        solve_time_s=time.perf_counter() - t0,
        station=station,
        deadline_s=deadline,
        details={
            "solver": "outer-approximation (HiGHS MILP + IPOPT)",
            "rounds": rounds,
            "orders_timed": len(timed_orders),
            "binaries": master.p,
            "free_pairs": len(station.free_block_pairs),
            "relative_gap": relative_gap,
        },
        bound_source="outer approximation: HiGHS's dual bound on the MILP of tangent cuts "
        "(tangents of a convex g lie below it: a relaxation)",
    )


__all__ = ["RELATIVE_GAP", "solve_mean_outer"]
