"""Minimum makespan with every operation at its fastest, by OR-Tools CP-SAT (issue 18, "Scale").

The same problem as :mod:`stations.optimize.makespan` (a job shop generalised to zone blocks),
stated for a constraint solver instead of searched by hand: an integer start per operation,
S_b ≥ S_a + D_a on every fixed arc (robot order, precedences), one interval per zone block from
the start of its first operation to the end of its last (its length at least that of its own
operations and otherwise free: a block may wait inside for another robot; a one-operation
block is that operation's fixed-size interval), ``NoOverlap`` over the blocks of each zone, and
the makespan M ≥ S_i + D_i minimised. CP-SAT is the field's standard tool for this combinatorial
half of the problem: its lazy clause generation and no-overlap propagators prove job shops the
hand-written branch and bound cannot (ft10: scripts/bench_cpsat.py).

CP-SAT works on integers. Durations are counted in ticks of ``resolution_s`` and rounded
**down**, so the model's optimum is a valid lower bound on the true minimum makespan (shorter
durations never lengthen a schedule); the zone orders it finds are then re-timed with the true
durations (earliest starts, :func:`stations.model.graph.earliest_starts`), which is a feasible
schedule and so an upper bound. With integer durations (job-shop instances) the two agree
exactly; otherwise the gap is at most one tick per operation on the critical path, and the
result says ``optimal`` only when the gap is within :data:`OPTIMALITY_TOLERANCE_S`.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from stations.errors import StationsError
from stations.model.graph import earliest_starts, predecessor_lists, topological_order
from stations.model.schedule import zone_orders_from_starts
from stations.model.station import Station
from stations.optimize.makespan import TIME_LIMIT_S, build_makespan, solve_makespan
from stations.optimize.result import OptimizationResult

#: Tick of the integer model for non-integer durations [s]: 1 µs, so the re-timed schedule is
#: within n_critical µs of the model's bound (90 operations: < 0.1 ms, a tenth of the planner's
#: 1 ms sample); CP-SAT propagates bounds, so large integer domains cost it little.
RESOLUTION_S = 1e-6
#: CP-SAT's full-problem subsolvers (its LNS workers stay). Measured on 2 loaded cores,
#: CPU seconds to prove ft10 / la16 / la17 / la18 / la19 / la20 with the default portfolio of
#: eight against these two: 28.4 / 12.5 / 2.0 / 13.3 / 21.9 / 13.6 against 7.8 / 3.3 / 0.3 /
#: 1.1 / 7.4 / 2.4 (issue 18 notes; the default interleaves all eight on two threads, so the
#: linear-relaxation search that proves these gets an eighth of them; adding max_lp gave
#: 15.0 / 5.3 / 1.6 / 5.1 / 13.9 / 6.1).
SUBSOLVERS = ("default_lp", "no_lp")
#: Wall time the branch and bound gets inside :func:`solve_minimum_makespan` before CP-SAT takes
#: over [s]. Measured (issue 18 notes): the branch and bound proves seeded welding stations up
#: to 8 robots x 320 operations in <= 0.1 s, where CP-SAT's model build and presolve alone take
#: 0.3-3.4 s; on job shops it stalls (ft10: 1125 vs 930 after 60 s) while CP-SAT proves them.
#: One second is ten times the branch and bound's easy cases and small against CP-SAT's hard ones.
PORTFOLIO_BNB_S = 1.0
#: Gap between the re-timed makespan and the model's bound under which a result is reported
#: optimal [s]: one planner sample.
OPTIMALITY_TOLERANCE_S = 1e-3


def solve_makespan_cpsat(
    station: Station,
    *,
    time_limit_s: float | None = None,
    workers: int = 2,
    resolution_s: float = RESOLUTION_S,
) -> OptimizationResult:
    """Minimum makespan with d_i = d̲_i by CP-SAT (see the module docstring).

    Args:
        station: the station (its deadline is not imposed; it is only compared).
        time_limit_s: CP-SAT's wall-time limit [s] (None: 60 s, as the branch and bound's);
            when hit the status is ``limit``.
        workers: CP-SAT's search workers (the machine has 2 cores).
        resolution_s: tick of the integer model for non-integer durations [s].

    Returns:
        objective = makespan of the re-timed schedule [s], bound = proven lower bound [s], the
        earliest-start schedule of the best zone orders, and those orders.

    Raises:
        StationsError: bad arguments, or CP-SAT found no schedule within its limit.
    """
    from ortools.sat.python import cp_model  # here: the import costs ~0.5 s

    time_limit_s = TIME_LIMIT_S if time_limit_s is None else time_limit_s
    for name, value in (("time_limit_s", time_limit_s), ("resolution_s", resolution_s)):
        if not (value > 0 and math.isfinite(value)):
            raise StationsError(f"makespan (CP-SAT): {name} = {value!r}; must be > 0")
    t0 = time.perf_counter()
    problem = build_makespan(station)
    d = np.asarray(problem.durations_s, dtype=float)
    integral = bool(np.all(np.abs(d - np.round(d)) <= 1e-12 * np.maximum(1.0, np.abs(d))))
    tick = 1.0 if integral else float(resolution_s)
    p = [int(round(x)) if integral else int(math.floor(x / tick)) for x in d]
    horizon = int(sum(p))
    model = cp_model.CpModel()
    s = [model.NewIntVar(0, horizon, f"S{i}") for i in range(len(p))]
    for a, b in problem.arcs:
        model.Add(s[b] >= s[a] + p[a])
    by_zone: dict[str, list[int]] = {}  # zone → its blocks (indices into problem.blocks)
    intervals = []
    for k, ((first, last, _, zone), block) in enumerate(
        zip(problem.blocks, station.blocks, strict=True)
    ):
        if first == last:  # one operation: the block is that operation's interval
            intervals.append(model.NewFixedSizeIntervalVar(s[first], p[first], f"B{k}"))
        else:  # it spans at least its own operations (robot order), and may wait inside
            own = sum(p[station.index(i)] for i in block.operation_ids)
            size = model.NewIntVar(own, horizon, f"P{k}")
            end = model.NewIntVar(0, horizon, f"E{k}")
            model.Add(end == s[last] + p[last])
            intervals.append(model.NewIntervalVar(s[first], size, end, f"B{k}"))
        by_zone.setdefault(zone, []).append(k)
    for ks in by_zone.values():
        if len(ks) > 1:
            model.AddNoOverlap([intervals[k] for k in ks])
    makespan = model.NewIntVar(0, horizon, "M")
    for i, x in enumerate(p):
        model.Add(makespan >= s[i] + x)
    model.Minimize(makespan)
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = float(time_limit_s)
    solver.parameters.num_workers = int(workers)
    solver.parameters.random_seed = 0
    solver.parameters.interleave_search = True  # deterministic: same schedule every run
    solver.parameters.subsolvers.extend(SUBSOLVERS)
    code = solver.Solve(model)
    if code not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        raise StationsError(
            f"makespan (CP-SAT): no schedule within {time_limit_s} s "
            f"(solver status {solver.StatusName(code)})"
        )
    # The zone orders of the solution, re-timed with the true durations.
    arcs = list(problem.arcs)
    for ks in by_zone.values():
        ks = sorted(ks, key=lambda k: (solver.Value(s[problem.blocks[k][0]]), k))
        arcs += [
            (problem.blocks[a][1], problem.blocks[b][0]) for a, b in zip(ks, ks[1:], strict=False)
        ]
    n = len(p)
    starts_arr = earliest_starts(topological_order(n, arcs), predecessor_lists(n, arcs), d)
    objective = float(np.max(starts_arr + d))
    bound = min(float(solver.BestObjectiveBound()) * tick, objective)
    proven = code == cp_model.OPTIMAL and objective - bound <= (
        1e-9 * max(1.0, objective) if integral else OPTIMALITY_TOLERANCE_S
    )
    ids = station.operation_ids
    starts = dict(zip(ids, (float(x) for x in starts_arr), strict=True))
    msg = (
        f"minimum makespan {objective:.6g} s proven by CP-SAT"
        if proven
        else f"best makespan {objective:.6g} s, bound {bound:.6g} s (CP-SAT "
        f"{solver.StatusName(code).lower()})"
    )
    if objective > station.deadline_s + 1e-9:
        msg += f"; exceeds the deadline {station.deadline_s:.6g} s"
    return OptimizationResult(
        method="makespan",
        status="optimal" if proven else "limit",
        message=msg,
        objective=objective,
        objective_unit="s",
        bound=bound,
        durations_s={op.id: op.d_min_s for op in station.operations},
        starts_s=starts,
        zone_orders=zone_orders_from_starts(station, starts),
        solve_time_s=time.perf_counter() - t0,
        station=station,
        deadline_s=None,
        details={
            "solver": "cp-sat",
            "tick_s": tick,
            "branches": int(solver.NumBranches()),
            "pairs": len(problem.pairs),
        },
        bound_source="CP-SAT's best objective bound on durations rounded down to ticks",
    )


def solve_minimum_makespan(
    station: Station, *, time_limit_s: float | None = None
) -> OptimizationResult:
    """Minimum makespan with d_i = d̲_i by the better of the two exact solvers for the station.

    The branch and bound (:func:`stations.optimize.makespan.solve_makespan`) runs first, for
    :data:`PORTFOLIO_BNB_S`; if it has not proven its schedule by then, CP-SAT
    (:func:`solve_makespan_cpsat`) gets the rest of ``time_limit_s``. The result is the better
    schedule of the two, with the larger of their proven bounds (both are valid lower bounds
    on the same problem), and ``details["solver"]`` names who found it.

    Args:
        station: the station (its deadline is not imposed; it is only compared).
        time_limit_s: wall-time limit of both together [s] (None: :data:`TIME_LIMIT_S`).
    """
    t0 = time.perf_counter()
    limit = TIME_LIMIT_S if time_limit_s is None else float(time_limit_s)
    if not (limit > 0 and math.isfinite(limit)):
        raise StationsError(f"makespan: time_limit_s = {time_limit_s!r}; must be > 0")
    try:
        bnb = solve_makespan(station, time_limit_s=min(PORTFOLIO_BNB_S, limit))
    except StationsError:  # no schedule within its budget: CP-SAT alone
        bnb = None
    left = limit - (time.perf_counter() - t0)
    if bnb is not None and (bnb.status == "optimal" or left <= 0):
        return _portfolio(bnb, bnb, "branch and bound", t0)
    try:
        cp = solve_makespan_cpsat(station, time_limit_s=max(left, 1e-3))
    except StationsError:
        if bnb is None:  # neither found a schedule within the limit
            raise
        return _portfolio(bnb, bnb, "branch and bound", t0)  # CP-SAT found none: B&B's stands
    if bnb is None or cp.objective < bnb.objective:
        return _portfolio(cp, cp if bnb is None else bnb, "cp-sat", t0)
    return _portfolio(bnb, cp, "branch and bound", t0)


def _portfolio(
    best: OptimizationResult, other: OptimizationResult, solver: str, t0: float
) -> OptimizationResult:
    """``best`` as method ``makespan``'s result, its bound the larger of the two proven ones."""
    bound = min(max(best.bound, other.bound), best.objective)
    proven = best.status == "optimal" or best.objective - bound <= OPTIMALITY_TOLERANCE_S
    msg = (
        f"minimum makespan {best.objective:.6g} s proven ({solver})"
        if proven
        else f"best makespan {best.objective:.6g} s ({solver}), bound {bound:.6g} s (time limit)"
    )
    if best.objective > best.station.deadline_s + 1e-9:
        msg += f"; exceeds the deadline {best.station.deadline_s:.6g} s"
    return dataclasses.replace(
        best,
        method="makespan",
        status="optimal" if proven else "limit",
        message=msg,
        bound=bound,
        solve_time_s=time.perf_counter() - t0,
        details={**best.details, "solver": solver},
        bound_source=best.bound_source if bound <= best.bound else other.bound_source,
    )


def minimum_makespan_orders(
    station: Station, time_limit_s: float | None = None
) -> dict[str, tuple[str, ...]]:
    """Zone orders of the minimum expected makespan (D = d̲ + E[E]; the best found within
    ``time_limit_s`` by :func:`solve_minimum_makespan`)."""
    result = solve_minimum_makespan(station, time_limit_s=time_limit_s)
    return {z: tuple(k) for z, k in result.zone_orders.items()}


__all__ = [
    "PORTFOLIO_BNB_S",
    "minimum_makespan_orders",
    "solve_makespan_cpsat",
    "solve_minimum_makespan",
]
