"""A peak-power cap on a station: the summed power of robots on one supply stays below a cap.

All robots of a station share one supply (one feed, one peak-demand meter): a station file
cannot split them yet. Each move operation i has a peak-power signature p̂_i(d) (non-
increasing and convex in d, :mod:`sigfit.peak`), and each robot r a standstill power H_r (the
largest its moves' sweeps sampled at their stop points): a robot that is not moving (a weld, a
zone wait, before and after its cycle) draws at most H_r.

**The formulation** (added to the mean MINLP of :mod:`stations.optimize.energy_problem`). For
every pair (i, j) of move operations on different robots that can overlap in time (no path of
robot order and precedences between them, time windows [h, t_d − q] that intersect), two
binaries say whether i ends before j starts (u_ij) or j before i (v_ij), u + v ≤ 1:

    S_j ≥ C_i − M_ij (1 − u_ij),   S_i ≥ C_j − M_ji (1 − v_ij)                     (separation)

and for every move i and every other robot r' a level A_ir' that bounds what r' draws while i
runs:

    A_ir' ≥ H_r',   A_ir' ≥ p̂_j(d_j) − p̂_j(d̲_j)·(u_ij + v_ij)  for j on r'       (overlap)
    p̂_i(d_i) + Σ_{r'≠r} A_ir' ≤ P,   Σ_r H_r ≤ P,   P ≤ cap                          (cap)

**What is guaranteed.** At any instant t either no move runs (the robots draw ≤ Σ H_r ≤ P),
or some move i runs; every other robot then runs a move j that overlaps i (so u_ij = v_ij = 0
and A_ir' ≥ p̂_j(d_j)) or stands still (≤ H_r' ≤ A_ir'). So the station's modelled power —
each running move at its p̂_i(d_i), each standing robot at H_r — never exceeds P ≤ cap. It is a
cap on the model: p̂ lies on or above every peak its sweep sampled, and each result's
schedule is evaluated again by :func:`modelled_peak_w` (an independent sweep over the
schedule's events), and where robot code exists it is re-run through the energy chain
(``esig optimize DIR`` and ``esig demo``: the peak of the robots' summed traces,
:mod:`stations.rapid_io.peak_check`). Every constraint is convex in
(d, S, A, P) for fixed binaries, so BONMIN's B-BB proves the optimum (``structure="exact"``).

**Large stations** (more than :data:`EXACT_PAIRS` pairs that can overlap): the binaries are
fixed from a reference schedule, the uncapped ``mean`` optimum (``structure="fixed"``): every
pair disjoint there is kept apart by an arc S_j ≥ C_i, every other pair counts as overlapping,
and the zone orders stay; one convex NLP (IPOPT). Its result meets the same guarantee, but it
is optimal only for that structure: its bound is the uncapped optimum's (the cap only removes
schedules), and the status is ``limit`` with that gap.

Objectives: ``energy`` (min Σ g_i s.t. P ≤ cap), ``peak`` (min P, the modelled bound; a cap,
if given, still holds), ``weighted`` (min Σ g_i + w·P, w [J/W] given).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca
import numpy as np

from stations.errors import InfeasibleError, StationsError
from stations.model.schedule import zone_orders_from_starts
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
from stations.optimize.mean import TIME_LIMIT_S, bonmin_options, solve_bonmin, solve_mean
from stations.optimize.result import OptimizationResult
from stations.optimize.solver_output import captured_solver_output
from stations.optimize.timing import IPOPT_OPTIONS

PEAK_OBJECTIVES = ("energy", "peak", "weighted")
STRUCTURES = ("auto", "exact", "fixed")

EXACT_PAIRS = 16
"""Above this many pairs of moves that can overlap, ``structure="auto"`` fixes the overlap
structure (module docstring). Measured on seeded random stations (two binaries per pair, cap at
80 % of the uncapped modelled peak, 2 cores shared with 3 other jobs): BONMIN proves 4 pairs in
3 s, 16 in 26 s, and stops at its 120 s limit with 35."""

CAP_MARGIN = 1e-5
"""The solver keeps P ≤ cap·(1 − CAP_MARGIN), so that restoring exact feasibility stays below the
cap: restoring shortens durations by the solver's accumulated tolerance (measured up to 2e-6 s
on Station A with 170 separations), which raises p̂ by up to 2e-6 of the cap there. A result
whose restored schedule still exceeds the cap gets status ``error`` (never a false claim)."""


class PeakCapInfeasible(InfeasibleError):
    """A cap below what any schedule can meet under the model; ``least_bound_w`` [W] is the
    smallest achievable modelled bound (objective ``peak``)."""

    def __init__(self, message: str, least_bound_w: float) -> None:
        super().__init__(message)
        self.least_bound_w = least_bound_w


_SEPARATED_TOLERANCE_S = 1e-9  # a reference pair this close counts as disjoint (the check's)


@dataclass(frozen=True)
class PeakModel:
    """What the cap sees of a station: the moves' p̂ and the robots' standstill powers.

    Attributes:
        moves: indices of the operations with a peak-power signature (every move).
        standstill_w: robot -> H_r [W].
    """

    moves: tuple[int, ...]
    standstill_w: Mapping[str, float]

    @classmethod
    def of(cls, station: Station) -> PeakModel:
        """Raises: StationsError naming the moves without p̂ (or a cyclic station)."""
        if station.is_cyclic:
            raise StationsError(f"station {station.name}: a peak cap needs an acyclic station")
        ops = station.operations
        missing = [op.id for op in ops if op.kind == "move" and op.peak_power is None]
        if missing:
            raise StationsError(
                f"station {station.name}: moves {', '.join(missing[:6])}"
                f"{' …' if len(missing) > 6 else ''} have no peak-power signature p̂ (a library "
                "made before peaks were recorded, or a synthetic table without them: re-run "
                "esig signatures; in a station file give each move a peak_power)"
            )
        moves = tuple(k for k, op in enumerate(ops) if op.peak_power is not None)
        standstill = {r: 0.0 for r in station.robots}
        for k in moves:
            r = ops[k].robot
            standstill[r] = max(standstill[r], ops[k].peak_power.standstill_power_w)
        return cls(moves, standstill)

    def power_w(self, station: Station, k: int, duration_s: Any) -> Any:
        return station.operations[k].peak_power.power_w(duration_s)


def modelled_peak_w(
    station: Station, durations_s: Mapping[str, float], starts_s: Mapping[str, float]
) -> float:
    """The peak of the station's modelled power over a schedule [W]: each running move at
    p̂_i(d_i), each robot not running a move at H_r, summed; evaluated at every start and end
    (the sum is piecewise constant between them). Independent of the optimiser's A and P."""
    model = PeakModel.of(station)
    ops = station.operations
    d = station.deterministic_durations_s(durations_s)
    intervals = []
    for k in model.moves:
        s = float(starts_s[ops[k].id])
        c = s + float(d[k]) + ops[k].mean_extra_s
        if c > s:
            intervals.append((ops[k].robot, s, c, float(model.power_w(station, k, d[k]))))
    peak = sum(model.standstill_w.values())
    for t in {s for _, s, _, _ in intervals} | {c for _, _, c, _ in intervals}:
        level = dict(model.standstill_w)
        for robot, s, c, p in intervals:
            if s <= t < c:
                level[robot] = p
        peak = max(peak, sum(level.values()))
    return float(peak)


@dataclass
class PeakProblem:
    """A built peak-capped problem (module docstring): inspect, then :func:`solve_peak_problem`.

    Attributes:
        energy: the mean (exact) or timing (fixed) energy problem it extends.
        model: the moves' p̂ and the standstill powers.
        level: P/W0, the modelled peak bound (MX); power_scale_w: W0 [W].
        structure: ``"exact"`` or ``"fixed"``.
        pairs: (i, j) of moves on different robots that can overlap (exact) / overlap in the
            reference (fixed).
        separations: fixed: the arcs (i, j), C_i ≤ S_j, kept from the reference.
        overlap_binaries: exact: (u_ij, v_ij) per pair.
        cap_w, objective, weight_j_per_w: what was asked.
        reference: fixed: the uncapped optimum the structure came from.
    """

    energy: EnergyProblem
    model: PeakModel
    level: Any
    power_scale_w: float
    structure: str
    pairs: tuple[tuple[int, int], ...]
    separations: tuple[tuple[int, int], ...] = ()
    overlap_binaries: list[tuple[Any, Any]] = field(default_factory=list)
    cap_w: float | None = None
    objective: str = "energy"
    weight_j_per_w: float = 0.0
    reference: OptimizationResult | None = None

    def __str__(self) -> str:
        return (
            f"PeakProblem({self.energy}; structure {self.structure}, {len(self.pairs)} "
            f"overlap pairs, {2 * len(self.overlap_binaries)} overlap binaries, "
            f"{len(self.separations)} fixed separations, cap {self.cap_w} W, objective "
            f"{self.objective})"
        )


def overlap_candidates(
    station: Station, model: PeakModel, head_s: np.ndarray, tail_s: np.ndarray, deadline_s: float
) -> tuple[tuple[int, int], ...]:
    """Pairs (i < j) of moves on different robots that can overlap in some feasible schedule:
    no path of robot order or precedences between them and intersecting windows
    [h, t_d − q] (earliest start, latest completion)."""
    ops, reach = station.operations, station.base_reachability
    latest = deadline_s - tail_s
    out = []
    for a, i in enumerate(model.moves):
        for j in model.moves[a + 1 :]:
            if ops[i].robot == ops[j].robot or reach[i, j] or reach[j, i]:
                continue
            if head_s[i] < latest[j] and head_s[j] < latest[i]:
                out.append((i, j))
    return tuple(out)


def build_peak(
    station: Station,
    deadline_s: float | None = None,
    *,
    cap_w: float | None = None,
    objective: str = "energy",
    weight_j_per_w: float | None = None,
    structure: str = "auto",
    time_limit_s: float | None = None,
    reference: OptimizationResult | None = None,
) -> PeakProblem:
    """Stage 1: the capped problem (module docstring), with the solver attached.

    ``reference``: the uncapped ``mean`` optimum at this deadline, when the caller has it
    (structure ``fixed`` takes its overlap structure; solved here otherwise).

    Raises:
        StationsError: a bad objective, structure, cap or weight, or moves without p̂;
        InfeasibleError: the deadline is below the minimum makespan.
    """
    if objective not in PEAK_OBJECTIVES:
        raise StationsError(f"objective: {objective!r} is not one of {', '.join(PEAK_OBJECTIVES)}")
    if structure not in STRUCTURES:
        raise StationsError(f"structure: {structure!r} is not one of {', '.join(STRUCTURES)}")
    if cap_w is not None and not (np.isfinite(cap_w) and cap_w > 0):
        raise StationsError(f"peak cap: {cap_w!r} W is not a positive number")
    if objective == "energy" and cap_w is None:
        raise StationsError("objective energy with a peak model needs a peak cap [W]")
    if (objective == "weighted") != (weight_j_per_w is not None):
        raise StationsError(
            f"weight: {weight_j_per_w!r} J/W; objective weighted needs one, the others none"
        )
    if weight_j_per_w is not None and not (np.isfinite(weight_j_per_w) and weight_j_per_w >= 0):
        raise StationsError(f"weight: {weight_j_per_w!r} J/W is not a number >= 0")
    deadline = station.deadline_s if deadline_s is None else float(deadline_s)
    time_limit_s = TIME_LIMIT_S if time_limit_s is None else float(time_limit_s)
    model = PeakModel.of(station)
    fastest = solve_minimum_makespan(station, time_limit_s=min(MAKESPAN_TIME_LIMIT_S, time_limit_s))
    if fastest.bound > deadline * (1 + 1e-9):
        raise InfeasibleError(
            f"deadline {deadline:.6g} s is below the minimum makespan {fastest.bound:.6g} s"
        )
    _, _, head0, tail0 = fix_pairs_by_deadline(station, deadline)
    candidates = overlap_candidates(station, model, head0, tail0, deadline)
    if structure == "auto":
        structure = "exact" if len(candidates) <= EXACT_PAIRS else "fixed"
    separations: tuple[tuple[int, int], ...] = ()
    pairs = candidates
    if structure == "exact":
        energy = build_energy_problem(station, deadline, None, dict(fastest.starts_s))
    else:
        if reference is None:
            reference = solve_mean(station, deadline, time_limit_s=time_limit_s, fastest=fastest)
        pairs, separations = _reference_structure(station, candidates, reference)
        energy = build_energy_problem(
            station, deadline, reference.zone_orders, dict(reference.starts_s)
        )
    ops, opti, T = station.operations, energy.opti, energy.time_scale_s
    timed_pos = {k: j for j, k in enumerate(energy.timed)}

    def duration(k: int) -> Any:  # d_k [s], a variable or a constant
        return T * energy.durations[timed_pos[k]] if k in timed_pos else ops[k].d_min_s

    def completion(k: int) -> Any:  # C̃_k = s̃_k + D̃_k
        return energy.starts[k] + (duration(k) + ops[k].mean_extra_s) / T

    def p_hat(k: int) -> Any:  # p̂_k(d_k) [W]
        return model.power_w(station, k, duration(k))

    p_max = {k: float(model.power_w(station, k, ops[k].d_min_s)) for k in model.moves}
    W0 = sum(
        max([p_max[k] for k in model.moves if ops[k].robot == r] + [model.standstill_w[r]])
        for r in station.robots
    )
    W0 = W0 if W0 > 0 else 1.0
    # --- variables: the level P/W0, then each move's A_ir'/W0 (continuous, before binaries).
    level = opti.variable()
    others = {
        k: [r for r in station.robots if r != ops[k].robot and _runs_moves(model, ops, r)]
        for k in model.moves
    }
    A = {(k, r): opti.variable() for k in model.moves for r in others[k]}
    binaries: list[tuple[Any, Any]] = []
    if structure == "exact":
        binaries = [(opti.variable(), opti.variable()) for _ in pairs]
    # --- objective
    E = sum(ops[k].signature.energy_j(T * energy.durations[j], exp=ca.exp) for j, k in
            enumerate(energy.timed))  # fmt: skip
    E0 = energy.energy_scale_j
    if objective == "energy":
        opti.minimize(E / E0)
    elif objective == "peak":
        opti.minimize(level)
    else:
        opti.minimize((E + weight_j_per_w * W0 * level) / E0)
    # --- constraints
    # Every robot standing still at once.
    opti.subject_to(level >= sum(model.standstill_w.values()) / W0)
    if cap_w is not None:
        opti.subject_to(level <= cap_w * (1 - CAP_MARGIN) / W0)
    for (_k, r), a in A.items():  # r' standing still while k runs draws at most H_r'
        opti.subject_to(a >= model.standstill_w[r] / W0)
    for k in model.moves:  # k running, with what each other robot may draw meanwhile
        rest = sum(A[(k, r)] for r in others[k]) if others[k] else 0
        rest_const = sum(model.standstill_w[r] for r in station.robots
                         if r != ops[k].robot and r not in others[k])  # fmt: skip
        opti.subject_to(p_hat(k) / W0 + rest + rest_const / W0 <= level)
    if structure == "exact":
        latest = (deadline - tail0) / T
        for (i, j), (u, v) in zip(pairs, binaries, strict=True):
            opti.subject_to(opti.bounded(0, u, 1))
            opti.subject_to(opti.bounded(0, v, 1))
            opti.subject_to(u + v <= 1)
            # tight big-M: C_i − S_j ≤ latest C_i − earliest S_j
            m_ij = max(0.0, latest[i] - head0[j] / T)
            m_ji = max(0.0, latest[j] - head0[i] / T)
            opti.subject_to(energy.starts[j] >= completion(i) - m_ij * (1 - u))
            opti.subject_to(energy.starts[i] >= completion(j) - m_ji * (1 - v))
            for a, b in ((i, j), (j, i)):  # b's draw counts in a's level unless separated
                opti.subject_to(A[(a, ops[b].robot)] >= (p_hat(b) - p_max[b] * (u + v)) / W0)
            # initial guess: the fastest schedule's relation of the pair
            s_i, s_j = fastest.starts_s[ops[i].id], fastest.starts_s[ops[j].id]
            opti.set_initial(u, 1.0 if s_i + ops[i].d_min_s <= s_j else 0.0)
            opti.set_initial(v, 1.0 if s_j + ops[j].d_min_s <= s_i else 0.0)
    else:
        for i, j in separations:
            opti.subject_to(energy.starts[j] >= completion(i))
        for i, j in pairs:
            for a, b in ((i, j), (j, i)):
                opti.subject_to(A[(a, ops[b].robot)] >= p_hat(b) / W0)
    opti.set_initial(level, 1.0)
    for a in A.values():
        opti.set_initial(a, 1.0)
    # --- solver
    if energy.binaries or binaries:
        n_cont = energy.starts.numel() + (
            0 if energy.durations is None else energy.durations.numel()
        )
        mask = (
            [False] * n_cont
            + [True] * len(energy.binaries)
            + [False] * (1 + len(A))
            + [True] * (2 * len(binaries))
        )
        if len(mask) != opti.nx:
            raise StationsError(f"peak: discrete mask of {len(mask)} for {opti.nx} variables")
        energy.minlp = (mask, bonmin_options(time_limit_s))
        opti.solver("bonmin", {"discrete": mask, "print_time": False}, energy.minlp[1])
    else:
        energy.minlp = None
        opti.solver(
            "ipopt",
            {"print_time": False},
            {**IPOPT_OPTIONS, "max_wall_time": float(time_limit_s)},
        )
    return PeakProblem(
        energy=energy,
        model=model,
        level=level,
        power_scale_w=W0,
        structure=structure,
        pairs=pairs,
        separations=separations,
        overlap_binaries=binaries,
        cap_w=cap_w,
        objective=objective,
        weight_j_per_w=0.0 if weight_j_per_w is None else float(weight_j_per_w),
        reference=reference,
    )


def _runs_moves(model: PeakModel, ops: Any, robot: str) -> bool:
    return any(ops[k].robot == robot for k in model.moves)


def _reference_structure(
    station: Station, candidates: tuple[tuple[int, int], ...], reference: OptimizationResult
) -> tuple[tuple[tuple[int, int], ...], tuple[tuple[int, int], ...]]:
    """(pairs that overlap in the reference, arcs that keep the others apart)."""
    ops = station.operations
    d = station.expected_durations_s(reference.durations_s)
    s = np.array([reference.starts_s[op.id] for op in ops])
    c = s + d
    overlapping, separations = [], []
    for i, j in candidates:
        if c[i] <= s[j] + _SEPARATED_TOLERANCE_S:
            separations.append((i, j))
        elif c[j] <= s[i] + _SEPARATED_TOLERANCE_S:
            separations.append((j, i))
        else:
            overlapping.append((i, j))
    return tuple(overlapping), tuple(separations)


def solve_peak(
    station: Station, deadline_s: float | None = None, **options: Any
) -> OptimizationResult:
    """The capped optimum (module docstring); ``options`` as :func:`build_peak`.

    Raises:
        PeakCapInfeasible: the cap is below what any schedule can meet under the model (the
            message gives the smallest achievable bound, from objective ``peak``);
        InfeasibleError: the deadline is below the minimum makespan.
    """
    t0 = time.perf_counter()
    problem = build_peak(station, deadline_s, **options)
    try:
        return solve_peak_problem(problem, t0=t0)
    except InfeasibleError:
        if problem.cap_w is None:
            raise
        least = solve_peak_problem(
            build_peak(
                station,
                deadline_s,
                objective="peak",
                structure=problem.structure,
                time_limit_s=options.get("time_limit_s"),
                reference=problem.reference,
            )
        )
        least_w = least.details["peak_bound_w"]
        if least.status != "error" and least_w <= problem.cap_w:
            # IPOPT's infeasibility detection is a local test; the least-peak schedule meets
            # the cap, so the capped problem is feasible and that schedule is one solution of
            # it (an upper bound on the capped optimum, not proven optimal): returned as such
            objective, unit = _objective(problem, least.energy_j, least_w)
            return replace(
                least,
                status="limit",
                message=f"{least.message}; the capped solve reported infeasible, but this "
                f"least-peak schedule meets the cap {problem.cap_w:.6g} W: a feasible "
                "schedule, not proven optimal",
                objective=objective,
                objective_unit=unit,
                bound=min(objective, problem.reference.bound)
                if problem.objective == "energy" and problem.reference is not None
                else float("-inf"),
                details={**least.details, "peak_cap_w": problem.cap_w},
                solve_time_s=time.perf_counter() - t0,
                bound_source="the uncapped mean optimum's bound (the cap only removes schedules)"
                if problem.objective == "energy" and problem.reference is not None
                else "none (the capped solve reported infeasible; a least-peak schedule)",
            )
        raise PeakCapInfeasible(
            f"peak cap {problem.cap_w:.6g} W is below the smallest achievable bound "
            f"{least.details['peak_bound_w']:.6g} W (structure {problem.structure}, deadline "
            f"{problem.energy.deadline_s:.6g} s)",
            least.details["peak_bound_w"],
        ) from None


def solve_peak_problem(problem: PeakProblem, t0: float | None = None) -> OptimizationResult:
    """Stage 2: solve, restore exact feasibility (keeping the separations), evaluate again."""
    t0 = time.perf_counter() if t0 is None else t0
    energy, station = problem.energy, problem.energy.station
    opti = energy.opti
    note = ""
    with captured_solver_output() as log:
        if energy.minlp is not None:
            sol, ok, stats, note = solve_bonmin(opti, energy.minlp)
        else:
            try:
                sol, ok = opti.solve(), True
            except RuntimeError:
                sol, ok = opti.debug, False
            stats = opti.stats()
    status_text = str(stats.get("return_status", "unknown"))
    if not ok and ("nfeasible" in status_text.lower() or status_text == "INFEASIBLE"):
        raise InfeasibleError(
            f"peak: the solver reports the capped problem infeasible ({status_text})"
        )
    durations, starts = extract_schedule(energy, sol)
    arcs = list(problem.separations)
    exact_pairs = problem.pairs if problem.structure == "exact" else ()
    for (i, j), (u, v) in zip(exact_pairs, problem.overlap_binaries, strict=True):
        if float(sol.value(u)) > 0.5:
            arcs.append((i, j))
        elif float(sol.value(v)) > 0.5:
            arcs.append((j, i))
    zone_orders = (
        dict(energy.zone_orders) if energy.zone_orders is not None
        else zone_orders_from_starts(station, starts)
    )  # fmt: skip
    durations, starts = restore_feasibility(
        station, durations, zone_orders, energy.deadline_s, extra_arcs=arcs
    )
    e = station.energy_j(durations)
    peak = modelled_peak_w(station, durations, starts)
    solver_value = float(sol.value(opti.f)) if ok else float("nan")
    objective, unit = _objective(problem, e, peak)
    status, bound, source = _certificate(problem, ok, status_text, solver_value, objective)
    over = problem.cap_w is not None and peak > problem.cap_w
    if over:  # CAP_MARGIN did not cover the restoration: say so rather than claim the cap
        status, bound, source = "error", float("-inf"), ""
    return OptimizationResult(
        method="mean+peak",
        status=status,
        message=(
            f"{'BONMIN B-BB' if energy.binaries or problem.overlap_binaries else 'IPOPT'}: "
            f"{status_text}; peak structure {problem.structure} ({len(problem.pairs)} overlap "
            f"pairs, {len(arcs)} separations), objective {problem.objective}"
            + (f"; modelled peak {peak:.9g} W above the cap {problem.cap_w:.9g} W" if over else "")
            + (f" ({note})" if note else "")
        ),
        objective=objective,
        objective_unit=unit,
        bound=bound,
        durations_s=durations,
        starts_s=starts,
        zone_orders=zone_orders,
        solve_time_s=time.perf_counter() - t0,
        station=station,
        deadline_s=energy.deadline_s,
        details={
            "solver": "bonmin" if energy.binaries or problem.overlap_binaries else "ipopt",
            "return_status": status_text,
            "peak_cap_w": problem.cap_w,
            "peak_bound_w": peak,
            "peak_objective": problem.objective,
            "peak_weight_j_per_w": problem.weight_j_per_w,
            "peak_structure": problem.structure,
            "overlap_pairs": len(problem.pairs),
            "separations": [(station.operations[i].id, station.operations[j].id) for i, j in arcs],
            "log": log,
        },
        bound_source=source,
    )


def _objective(problem: PeakProblem, energy_j: float, peak_w: float) -> tuple[float, str]:
    if problem.objective == "energy":
        return energy_j, "J"
    if problem.objective == "peak":
        return peak_w, "W"
    return energy_j + problem.weight_j_per_w * peak_w, "J"


def _certificate(
    problem: PeakProblem, ok: bool, status_text: str, solver_value: float, objective: float
) -> tuple[str, float, str]:
    """(status, bound, how the bound was obtained)."""
    if not ok:
        return ("limit" if "LIMIT" in status_text.upper() else "error", float("-inf"), "")
    scale = problem.power_scale_w if problem.objective == "peak" else problem.energy.energy_scale_j
    if problem.structure == "exact":
        gap = 1e-6  # bonmin_options' allowable_fraction_gap (IPOPT alone: a convex NLP)
        bound = min(objective, solver_value * scale * (1 - gap) - 1e-12)
        return "optimal", bound, "BONMIN B-BB / IPOPT on the convex peak-capped problem"
    ref = problem.reference
    if problem.objective == "energy" and ref is not None:
        return (
            "limit",
            min(objective, ref.bound),
            (
                "the uncapped mean optimum's bound (the cap only removes schedules); the result is "
                "optimal for the reference's overlap structure only"
            ),
        )
    return "limit", float("-inf"), "none (overlap structure fixed from the uncapped optimum)"
