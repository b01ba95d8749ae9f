"""The CasADi model shared by the ``timing`` and ``mean`` methods (thesis §3.3, paper A).

Both minimise Σ g_i(d_i) (3.1) over durations d_i of the operations with a signature and start
times S_i of all operations, subject to

* C_i = S_i + d_i + E[E_i]                       (3.2 with the mean of E_i),
* S_v ≥ C_u for robot order and precedences      (3.3),
* C_i ≤ t_d for every i                           (3.4–3.5 with γ read as "at the mean"),
* d̲_i ≤ d_i ≤ d̄_i,
* zone exclusion (2.3): ``timing`` fixes the order of every zone as arcs; ``mean`` adds one
  binary y_ab per free pair of blocks and the big-M disjunction
  S_first(b) ≥ C_last(a) − M_ab (1 − y_ab),  S_first(a) ≥ C_last(b) − M_ba y_ab.

Variables are scaled to order 1: times by T = t_d, energy by E0 = Σ g_i(d̲_i).

Pairs of blocks whose one order cannot meet t_d even at d = d̲ are fixed before the solve
(:func:`fix_pairs_by_deadline`), so only the open pairs get a binary.

Big-M constants are the tightest valid ones from bounds on the times themselves. In any
feasible schedule S_v ≥ h_v, the longest path to v with d = d̲ in the fixed DAG (robot order,
precedences, zone orders that those already force), and C_u ≤ t_d − q_u, with q_u the longest
path after u at d = d̲. When y_ab says "b first", the dropped constraint S_first(a) ≥ C_last(b)'s
counterpart must be slack: C_last(a) − S_first(b) ≤ (t_d − q_last(a)) − h_first(b) =: M_ab.
A larger M would only weaken the continuous relaxation that BONMIN's branch and bound uses.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from stations.errors import InfeasibleError, SolverSetupError, StationsError
from stations.model.graph import (
    earliest_starts,
    predecessor_lists,
    successor_lists,
    tails,
    topological_order,
)
from stations.model.station import Station, ZoneBlock


@dataclass
class EnergyProblem:
    """A built (not yet solved) energy problem: inspect, print, then solve.

    Attributes:
        station: the station.
        deadline_s: t_d imposed [s].
        opti: the CasADi Opti problem.
        starts: scaled starts s̃_i = S_i/T. Shape (n,) MX.
        timed: indices of the operations whose duration is a variable.
        durations: scaled durations d̃_j = d_j/T of the timed operations. Shape (m,) MX.
        time_scale_s: T [s].
        energy_scale_j: E0 [J].
        pairs: free block pairs with a binary (mean) — empty for timing.
        binaries: y_ab per pair (1: a first).
        big_m_s: (M_ab, M_ba) per pair [s].
        zone_orders: the fixed zone orders (timing) or None (mean).
        arc_pairs, arc_constraint: the arcs (u, v) and the vector constraint S_v − C_u ≥ 0
            (one row per arc, in that order), for its multipliers.
        sinks, deadline_constraint: operations with no successor and C_k ≤ t_d per sink.
        start_window_s, start_window_constraint: the box h_i ≤ S_i ≤ t_d − q_i − D_i [s] and
            its constraint (its upper side moves with t_d).
        duration_constraint, deadline_capped_rows: the box d̲_j ≤ d_j ≤ d̄_j of the timed
            operations, and its rows whose upper end is t_d (nothing tighter), which also move
            with t_d.
        minlp: for BONMIN, (discrete mask, options) as the solver was set up with
            (``stations.optimize.mean.solve_bonmin`` sets it up again to retry); None: IPOPT.
    """

    station: Station
    deadline_s: float
    opti: ca.Opti
    starts: ca.MX
    timed: tuple[int, ...]
    durations: ca.MX | None
    time_scale_s: float
    energy_scale_j: float
    pairs: tuple[tuple[ZoneBlock, ZoneBlock], ...] = ()
    binaries: list[ca.MX] = field(default_factory=list)
    big_m_s: list[tuple[float, float]] = field(default_factory=list)
    zone_orders: Mapping[str, Sequence[str]] | None = None
    arc_pairs: tuple[tuple[int, int], ...] = ()
    arc_constraint: Any = None
    sinks: tuple[int, ...] = ()
    deadline_constraint: Any = None
    start_window_s: tuple[np.ndarray, np.ndarray] | None = None
    start_window_constraint: Any = None
    duration_constraint: Any = None
    deadline_capped_rows: tuple[int, ...] = ()
    minlp: tuple[list[bool], dict] | None = None

    def __str__(self) -> str:
        return (
            f"EnergyProblem({self.station.name!r}: {len(self.station.operations)} operations, "
            f"{len(self.timed)} timed, {len(self.binaries)} zone-order binaries, "
            f"t_d = {self.deadline_s:g} s, T = {self.time_scale_s:g} s, "
            f"E0 = {self.energy_scale_j:g} J)"
        )


def time_bounds_s(
    station: Station, extra_arcs: Sequence[tuple[int, int]] = ()
) -> tuple[np.ndarray, np.ndarray]:
    """Heads h_i (earliest start) and tails q_i (longest path after C_i) at d = d̲ [s].

    Computed in the DAG of robot order, precedences, forced zone orders and ``extra_arcs``.
    """
    n = len(station.operations)
    arcs = station.arcs(extra=extra_arcs)
    order = topological_order(n, arcs)
    dur = station.expected_durations_s()
    return (
        earliest_starts(order, predecessor_lists(n, arcs), dur),
        tails(order, successor_lists(n, arcs), dur),
    )


def fix_pairs_by_deadline(
    station: Station, deadline_s: float
) -> tuple[
    tuple[tuple[int, int], ...], tuple[tuple[ZoneBlock, ZoneBlock], ...], np.ndarray, np.ndarray
]:
    """Fix the zone order of every pair of blocks for which one order cannot meet t_d.

    If a goes first the makespan is at least
    h_last(a) + D_last(a) + D_first(b) + q_first(b) with all durations at d̲; when that exceeds
    t_d, b must go first in every feasible schedule, so the pair needs no binary. Fixing an
    arc raises heads and tails, so this repeats until nothing changes.

    Returns:
        (fixed arcs, pairs still open, heads h [s], tails q [s] with the fixed arcs).
    """
    idx = station.index
    dur = station.expected_durations_s()
    fixed: list[tuple[int, int]] = []
    pairs = list(station.free_block_pairs)
    limit = deadline_s * (1 + 1e-9)
    while True:
        head, tail = time_bounds_s(station, fixed)
        remaining = []
        for a, b in pairs:
            fa, la = idx(a.operation_ids[0]), idx(a.operation_ids[-1])
            fb, lb = idx(b.operation_ids[0]), idx(b.operation_ids[-1])
            a_first = head[la] + dur[la] + dur[fb] + tail[fb]
            b_first = head[lb] + dur[lb] + dur[fa] + tail[fa]
            if a_first > limit and b_first <= limit:
                fixed.append((lb, fa))
            elif b_first > limit and a_first <= limit:
                fixed.append((la, fb))
            else:  # both possible (or both impossible: the makespan check has excluded that)
                remaining.append((a, b))
        if len(remaining) == len(pairs):
            return tuple(fixed), tuple(remaining), head, tail
        pairs = remaining


def pair_big_m_s(
    head_s: np.ndarray,
    tail_s: np.ndarray,
    deadline_s: float,
    a: tuple[int, int],
    b: tuple[int, int],
) -> tuple[float, float]:
    """(M_ab, M_ba) [s] of the pair of blocks a = (first, last), b = (first, last): the
    tightest valid big-M constants of the module docstring, C_last(a) − S_first(b) ≤ M_ab."""
    (fa, la), (fb, lb) = a, b
    return (
        max(0.0, (deadline_s - tail_s[la]) - head_s[fb]),
        max(0.0, (deadline_s - tail_s[lb]) - head_s[fa]),
    )


def build_energy_problem(
    station: Station,
    deadline_s: float,
    zone_orders: Mapping[str, Sequence[str]] | None,
    initial_starts_s: Mapping[str, float] | None = None,
) -> EnergyProblem:
    """Build the Opti problem; ``zone_orders`` None gives the MINLP with binaries."""
    # Over 100 lines as one function on purpose: the Opti problem in the CasADi examples'
    # marked stages (variables, objective, constraints, initial guess), each reading the
    # variables and bounds of the one before; the big-M derivation is in the module docstring.
    ops = station.operations
    n = len(ops)
    idx = station.index
    T = float(deadline_s)
    station.check_energy_range(T)  # a signature finite up to the station's t_d, maybe not to T
    if not any(op.is_timed for op in ops):
        raise StationsError(
            f"station {station.name}: no operation has an energy signature, so there is no "
            "energy to optimise (a RAPID station folder takes them from its library.h5: make "
            "one with esig signatures; --method makespan needs none)"
        )
    if zone_orders is not None:
        zone_arcs: tuple[tuple[int, int], ...] = station.zone_arcs(zone_orders)
        open_pairs: tuple[tuple[ZoneBlock, ZoneBlock], ...] = ()
        head_s, tail_s = time_bounds_s(station, zone_arcs)
    else:
        zone_arcs, open_pairs, head_s, tail_s = fix_pairs_by_deadline(station, T)
    d_min = np.array([op.d_min_s for op in ops])
    mu = np.array([op.mean_extra_s for op in ops])
    latest_start_s = T - tail_s - d_min - mu
    if np.any(head_s > latest_start_s + 1e-9 * T):
        k = int(np.argmax(head_s - latest_start_s))
        raise InfeasibleError(
            f"deadline {T:.6g} s is below the makespan "
            f"{head_s[k] + d_min[k] + mu[k] + tail_s[k]:.6g} s "
            f"of the path through {ops[k].id!r} at fastest durations"
        )
    timed = tuple(k for k, op in enumerate(ops) if op.is_timed)
    energy_fastest = sum(ops[k].energy_j(ops[k].d_min_s) for k in timed)
    E0 = energy_fastest if energy_fastest > 0 else 1.0

    opti = ca.Opti()
    # --- variables: scaled start times of all operations, scaled durations of timed ones.
    s = opti.variable(n)
    d = opti.variable(len(timed)) if timed else None
    # C̃ = s̃ + D̃ as one vector: fixed durations as constants, timed ones through a 0/1
    # placement matrix (one CasADi expression, not n: the build is ~5x faster, measured).
    fixed_dur = (d_min + mu) / T
    fixed_dur[list(timed)] = mu[list(timed)] / T
    completion = s + fixed_dur
    if timed:
        placement = ca.DM(n, len(timed))
        for j, k in enumerate(timed):
            placement[k, j] = 1.0
        completion = completion + ca.mtimes(placement, d)

    # --- objective: energy of the timed operations (3.1), in units of E0.
    if timed:
        energy = sum(ops[k].signature.energy_j(T * d[j], exp=ca.exp) for j, k in enumerate(timed))
        opti.minimize(energy / E0)
    else:
        opti.minimize(0)

    # --- constraints (each kind one vector constraint).
    # Time window of each start, from the longest paths (also the big-M source below).
    window = opti.bounded(head_s / T, s, np.maximum(latest_start_s, head_s) / T)
    opti.subject_to(window)
    # Duration bounds: as fast as the robot can, as slow as the signature is valid / allowed.
    duration_constraint = None
    deadline_capped: tuple[int, ...] = ()  # rows j whose upper bound is t_d itself
    if timed:
        upper = np.array([min(ops[k].upper_duration_s, T) for k in timed])
        duration_constraint = opti.bounded(d_min[list(timed)] / T, d, upper / T)
        opti.subject_to(duration_constraint)
        deadline_capped = tuple(j for j, k in enumerate(timed) if ops[k].upper_duration_s >= T)
    # Robot order, necessary precedences, forced and chosen zone orders: S_v ≥ C_u (3.3).
    arc_pairs = tuple(station.arcs(extra=zone_arcs))
    arc_constraint = None
    if arc_pairs:
        tail_ops, head_ops = [u for u, _ in arc_pairs], [v for _, v in arc_pairs]
        arc_constraint = s[head_ops] - completion[tail_ops] >= 0
        opti.subject_to(arc_constraint)
    # Deadline on the mean makespan: every completion before t_d (3.4–3.5).
    sinks = tuple(k for k in range(n) if not station.base_successors[k])
    deadline_constraint = completion[list(sinks)] <= 1.0
    opti.subject_to(deadline_constraint)
    # Zone exclusion as a disjunction per free pair of blocks (mean approximation).
    pairs: tuple[tuple[ZoneBlock, ZoneBlock], ...] = ()
    binaries: list[ca.MX] = []
    big_m: list[tuple[float, float]] = []
    if zone_orders is None:
        pairs = open_pairs
        for a, b in pairs:
            fa, la = idx(a.operation_ids[0]), idx(a.operation_ids[-1])
            fb, lb = idx(b.operation_ids[0]), idx(b.operation_ids[-1])
            m_ab, m_ba = pair_big_m_s(head_s, tail_s, T, (fa, la), (fb, lb))
            y = opti.variable()
            opti.subject_to(opti.bounded(0, y, 1))
            opti.subject_to(s[fb] >= completion[la] - (m_ab / T) * (1 - y))  # y = 1: a first
            opti.subject_to(s[fa] >= completion[lb] - (m_ba / T) * y)  # y = 0: b first
            binaries.append(y)
            big_m.append((m_ab, m_ba))

    # --- initial guess: the given starts (e.g. of the fastest schedule), durations at d̲.
    if initial_starts_s is not None:
        s0 = np.array([initial_starts_s[op.id] for op in ops]) / T
        opti.set_initial(s, np.clip(s0, head_s / T, np.maximum(latest_start_s, head_s) / T))
        for y, (a, b) in zip(binaries, pairs, strict=True):
            first_a = initial_starts_s[a.operation_ids[0]] <= initial_starts_s[b.operation_ids[0]]
            opti.set_initial(y, 1.0 if first_a else 0.0)
    else:
        opti.set_initial(s, head_s / T)
    if timed:
        opti.set_initial(d, d_min[list(timed)] / T)

    return EnergyProblem(
        station=station,
        deadline_s=T,
        opti=opti,
        starts=s,
        timed=timed,
        durations=d,
        time_scale_s=T,
        energy_scale_j=E0,
        pairs=pairs,
        binaries=binaries,
        big_m_s=big_m,
        zone_orders=zone_orders,
        arc_pairs=arc_pairs,
        arc_constraint=arc_constraint,
        sinks=sinks,
        deadline_constraint=deadline_constraint,
        start_window_s=(head_s, np.maximum(latest_start_s, head_s)),
        start_window_constraint=window,
        duration_constraint=duration_constraint,
        deadline_capped_rows=deadline_capped,
    )


def dual_bound_j(problem: EnergyProblem, solution: Any) -> float:
    """A rigorous lower bound on the energy of a fixed-order problem, by weak duality.

    With multipliers λ ≥ 0 of the precedence and deadline constraints (from IPOPT; any λ ≥ 0
    is valid), the Lagrangian L(x, λ) = Σ g_j(d_j)/E0 + Σ λ_a (C_u − S_v) + Σ ν_k (C_k − t_d)
    is separable, and its minimum over the box of start windows and duration bounds (which
    every feasible point satisfies) is q(λ) ≤ min Σ g_j(d_j)/E0. Each s̃_i is linear (box
    corner); each d̃_j is a convex 1-D problem solved on its derivative with brentq. For a
    convex problem at IPOPT's multipliers, E0·q(λ) equals the optimum up to the solver
    tolerance: the gap it leaves is a measured, not an assumed, optimality certificate.
    """
    if problem.binaries:
        raise SolverSetupError(
            f"dual_bound_j: station {problem.station.name!r} has {len(problem.binaries)} "
            "zone-order binaries; the bound holds only for fixed zone orders (method timing)"
        )
    ops = problem.station.operations
    n = len(ops)
    T, E0 = problem.time_scale_s, problem.energy_scale_j
    timed_pos = {k: j for j, k in enumerate(problem.timed)}
    fixed_dur = [(ops[k].d_min_s + ops[k].mean_extra_s) / T for k in range(n)]
    coef_s = np.zeros(n)
    coef_d = np.zeros(len(problem.timed))
    const = 0.0

    def add_completion(k: int, lam: float) -> None:
        nonlocal const
        coef_s[k] += lam
        if k in timed_pos:
            coef_d[timed_pos[k]] += lam
            const += lam * ops[k].mean_extra_s / T
        else:
            const += lam * fixed_dur[k]

    for (u, v), lam in zip(
        problem.arc_pairs, multipliers(problem, problem.arc_constraint, solution), strict=True
    ):
        add_completion(u, lam)
        coef_s[v] -= lam
    for k, nu in zip(
        problem.sinks, multipliers(problem, problem.deadline_constraint, solution), strict=True
    ):
        add_completion(k, nu)
        const -= nu
    lo_s, hi_s = problem.start_window_s
    q = const + float(np.sum(np.minimum(coef_s * lo_s / T, coef_s * hi_s / T)))
    for j, k in enumerate(problem.timed):
        sig, c = ops[k].signature, coef_d[j]
        lo, hi = ops[k].d_min_s / T, min(ops[k].upper_duration_s, T) / T

        def slope(x: float, sig: Any = sig, c: float = c) -> float:
            return T * float(sig.denergy_dd(T * x)) / E0 + c

        if slope(lo) >= 0:
            x = lo
        elif slope(hi) <= 0:
            x = hi
        else:
            x = brentq(slope, lo, hi, xtol=1e-15)
        q += float(sig.energy_j(T * x)) / E0 + c * x
    return q * E0


def multipliers(problem: EnergyProblem, constraint: Any, solution: Any) -> np.ndarray:
    """The multipliers ν ≥ 0 of a one-sided vector constraint (g ≤ b or g ≥ b), one per row
    (clipped at 0: IPOPT's may be −1e-12 on inactive rows; any ν ≥ 0 is dual-feasible)."""
    if constraint is None:
        return np.zeros(0)
    value = solution.value(problem.opti.dual(constraint))
    return np.maximum(0.0, np.atleast_1d(np.asarray(value, dtype=float)).ravel())


def box_upper_multipliers(problem: EnergyProblem, constraint: Any, solution: Any) -> np.ndarray:
    """The multipliers ≥ 0 of the upper sides of a box ``opti.bounded(lo, x, hi)``, one per row
    (CasADi returns a (lower, upper) pair per row, both ≥ 0)."""
    if constraint is None:
        return np.zeros(0)
    value = np.asarray(solution.value(problem.opti.dual(constraint)), dtype=float)
    return np.maximum(0.0, value.reshape(-1, 2)[:, 1])


def extract_schedule(
    problem: EnergyProblem, solution: Any
) -> tuple[dict[str, float], dict[str, float]]:
    """Durations and starts [s] of a solved problem, durations clipped into their bounds.

    The clip only removes the solver's feasibility tolerance (≤ 1e-8 of T); the evaluator then
    checks the clipped schedule as it will be executed.
    """
    ops = problem.station.operations
    T = problem.time_scale_s
    s = np.atleast_1d(np.asarray(solution.value(problem.starts), dtype=float)) * T
    durations = {op.id: op.d_min_s for op in ops}
    if problem.timed:
        d = np.atleast_1d(np.asarray(solution.value(problem.durations), dtype=float)) * T
        for j, k in enumerate(problem.timed):
            op = ops[k]
            durations[op.id] = float(np.clip(d[j], op.d_min_s, min(op.upper_duration_s, T)))
    starts = {op.id: float(max(0.0, s[k])) for k, op in enumerate(ops)}
    return durations, starts


def restore_feasibility(
    station: Station,
    durations_s: Mapping[str, float],
    zone_orders: Mapping[str, Sequence[str]],
    deadline_s: float,
    extra_arcs: Sequence[tuple[int, int]] = (),
) -> tuple[dict[str, float], dict[str, float]]:
    """Make a solver's schedule exactly feasible: earliest starts, deadline met to rounding.

    ``extra_arcs`` (u, v), S_v ≥ C_u, are kept beside the station's arcs (a peak cap's
    separations of operations in time, :mod:`stations.optimize.peak`).

    IPOPT meets constraints only to its tolerance (~1e-8 of T). Starts are recomputed as
    earliest starts, so every precedence and zone order holds exactly. Paths still longer than
    t_d (by that tolerance) are shortened where they are too long: every operation i with
    excess e_i = S_i + D_i + q_i − t_d > 0 (q_i: longest path after it) loses min(e_i, d_i − d̲_i)
    of its extension, repeated until no path is too long. Each cut is of the size of the
    solver tolerance, so the energy changes by the same order; the result's energy is then
    the energy of a feasible schedule, an honest upper bound on the optimum.
    """
    n = len(station.operations)
    arcs = station.arcs(zone_orders, extra=extra_arcs)
    order = topological_order(n, arcs)
    preds = predecessor_lists(n, arcs)
    succs = successor_lists(n, arcs)
    d_min = np.array([op.d_min_s for op in station.operations])
    mu = np.array([op.mean_extra_s for op in station.operations])
    dd = station.deterministic_durations_s(durations_s).copy()
    # Rounding: a makespan summed from d̲ can exceed an equal deadline by an ulp or two.
    limit = deadline_s + 1e-12 * max(1.0, deadline_s)
    for _ in range(100):
        starts = earliest_starts(order, preds, dd + mu)
        excess = starts + dd + mu + tails(order, succs, dd + mu) - deadline_s
        if float(np.max(starts + dd + mu)) <= limit:
            break
        too_long = excess > limit - deadline_s
        cut = np.minimum(excess, dd - d_min)
        dd = np.where(too_long, dd - np.maximum(cut, 0.0), dd)
    ids = station.operation_ids
    return (
        dict(zip(ids, map(float, dd), strict=True)),
        dict(zip(ids, map(float, starts), strict=True)),
    )
