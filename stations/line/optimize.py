"""Energy optimisation of a production line (thesis §3.4, L293–L299; Paper C).

Each station z is optimised on its own by a Chapter 3 method under its own γ_z, with
(Bonferroni, L297)

    γ ≤ 1 − Σ_z (1 − γ_z),

so that every station meets the deadline in the same cycle with probability ≥ γ. Two splits
of the line's miss probability ε = 1 − γ into ε_z = 1 − γ_z:

- ``even`` (the thesis): ε_z = ε / n.
- ``energy`` (beyond the thesis): the split that minimises Σ_z E_z(ε_z). At the optimum every
  station's marginal energy −dE_z/dε_z is equal. The marginal energy of a station's chance
  constraint is its multiplier: with the product form Σ log Φ ≥ log γ_z,
  −dE_z/dε_z = dE_z/dγ_z = m_z / γ_z, m_z = dE_z/d(log γ_z) (IPOPT's multiplier times the
  objective scale, :attr:`stations.chance.normal.NormalTimingSolution.chance_multiplier_j`).
  Modelling each station locally as E_z = a_z − b_z·log ε_z (b_z = ε_z·m_z/γ_z from the
  multiplier) gives the split ε_z ∝ b_z in closed form; it is re-solved a few rounds (each
  step geometrically damped towards the previous split), every station keeps a floor share
  (ε·:data:`FLOOR_SHARE`) and the best split found, even included, is returned.

Tool cleaning enters each station's chance constraint in one of two ways (``cleaning``):

- ``normal`` (the thesis): the station's stochastic part, cleaning jumps included, is
  approximated as normal (L141: "assumed to be, or possible to approximate as, normally
  distributed"; Fig. 2.2 is one robot's execution time, its jumps the cleaning levels), so
  the jumps enter the Chapter 3 methods by their mean and variance; the optimised timing is
  then simulated with the jumps as they are (L404), which shows where the approximation
  misses.
- ``bounded`` (beyond the thesis): :func:`cleaning_bounds`, which keeps P(X_z ≤ t_d) ≥ γ_z
  for discrete jumps at the price of timing every station for its rarer big cleanings.

The deadline is t_d = t^aim (policy 0), or t^aim raised by what policy 1 or 2 gains on the
unoptimised line's mean cycle time (L299). A station that misses t_d even at its fastest
timing cannot be optimised: it keeps its default timing and saves nothing (thesis Fig. 4.8,
station 8).

Every result is checked by simulating the line (:mod:`stations.line.simulate`): the cycle time
under policies 0, 1, 2 and P(every station meets t_d in a cycle) by Monte Carlo, with common
random numbers for the default and the optimised line.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from stations.errors import InfeasibleError, StationsError
from stations.line.line import Line, LineStation
from stations.line.simulate import (
    POLICIES,
    AimEstimate,
    LineRun,
    aim_probability,
    simulate_line,
    station_cycle_times_s,
)
from stations.methods import METHODS, STOCHASTIC_METHODS
from stations.model.stochastic import DiscreteDuration
from stations.optimize.cpsat import minimum_makespan_orders

SPLITS = ("even", "energy")
#: How tool cleaning enters each station's chance constraint (module docstring).
CLEANING_MODELS = ("normal", "bounded")
#: Chapter 3 method of every station unless asked otherwise: the normal approximation on the
#: zone orders of the minimum expected makespan (the orders the unoptimised station runs in,
#: so default and optimised differ in timing only).
DEFAULT_METHOD = "makespan+normal"
#: Smallest share of ε any station keeps in the energy split: estimated, 1/1000 of ε leaves
#: a station with an inactive constraint a finite γ_z (γ_z = 1 needs an infinite margin in
#: the normal approximation) at a cost below the Monte Carlo resolution of ε.
FLOOR_SHARE = 1e-3
#: Rounds of the energy split after the even one. Estimated: on the stand-in lines the
#: total energy changed by < 0.1 % after the second round.
ENERGY_SPLIT_ROUNDS = 3
DEFAULT_CYCLES = 100_000


@dataclass(frozen=True)
class StationPlan:
    """One station's timing in the line.

    Attributes:
        name: the station's name in the line.
        gamma: γ_z; deadline_s: t_d [s].
        status: ``optimal``, ``default`` (not optimised), ``infeasible`` (misses t_d even at
            its fastest: default timing) or ``error`` (the solver failed: default timing).
        durations_s: d_i [s] (empty: every d_i = d̲_i); zone_orders: per zone.
        energy_j, default_energy_j: Σ g_i(d_i) of this timing and of the default [J].
        multiplier_j: m_z = dE_z/d(log γ_z) [J] (0 when not optimised).
        message: how the solve ended.
    """

    name: str
    gamma: float
    deadline_s: float
    status: str
    durations_s: Mapping[str, float]
    zone_orders: Mapping[str, tuple[str, ...]]
    energy_j: float
    default_energy_j: float
    multiplier_j: float = 0.0
    message: str = ""

    @property
    def relative_energy(self) -> float:
        return self.energy_j / self.default_energy_j if self.default_energy_j > 0 else 1.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "gamma": self.gamma,
            "deadline_s": self.deadline_s,
            "status": self.status,
            "energy_j": self.energy_j,
            "default_energy_j": self.default_energy_j,
            "relative_energy": self.relative_energy,
            "multiplier_j": self.multiplier_j,
            "zone_orders": {z: list(k) for z, k in self.zone_orders.items()},
            "message": self.message,
        }


@dataclass(frozen=True)
class LineResult:
    """The optimised line and its check by simulation.

    Attributes:
        line: the line.
        policy: the policy whose cycle time set t_d.
        split: ``even`` or ``energy``; method: the Chapter 3 method of every station.
        cleaning: ``normal`` or ``bounded``, how cleaning enters the chance constraints.
        deadline_s: t_d [s].
        plans: per station, the optimised timing; defaults: the unoptimised timing.
        runs: ``default_p0`` … ``optimised_p2``: the simulated line per policy.
        aim: P(every station meets t_d) of the optimised and of the default line.
        splits_tried: total energy [J] of every split tried (even first).
        solve_time_s: wall time of the whole optimisation [s].
    """

    line: Line = field(repr=False)
    policy: int
    split: str
    method: str
    cleaning: str
    deadline_s: float
    plans: tuple[StationPlan, ...]
    defaults: tuple[StationPlan, ...]
    runs: Mapping[str, LineRun] = field(repr=False)
    aim: Mapping[str, AimEstimate]
    splits_tried: tuple[float, ...]
    n_cycles: int
    seed: int
    solve_time_s: float

    @property
    def energy_j(self) -> float:
        return float(sum(p.energy_j for p in self.plans))

    @property
    def default_energy_j(self) -> float:
        return float(sum(p.default_energy_j for p in self.plans))

    @property
    def relative_energy(self) -> float:
        """Σ optimised / Σ default energy; 1 for a line without any signature."""
        default = self.default_energy_j
        return self.energy_j / default if default > 0 else 1.0

    @property
    def line_gamma_bound(self) -> float:
        """1 − Σ_z (1 − γ_z): the probability the split guarantees (L297)."""
        return 1.0 - sum(1.0 - p.gamma for p in self.plans)

    def to_json_dict(self) -> dict[str, Any]:
        names = [s.name for s in self.line.stations]
        return {
            "line": self.line.describe(),
            "policy": self.policy,
            "split": self.split,
            "method": self.method,
            "cleaning": self.cleaning,
            "deadline_s": self.deadline_s,
            "relative_energy": self.relative_energy,
            "energy_j": self.energy_j,
            "default_energy_j": self.default_energy_j,
            "line_gamma_bound": self.line_gamma_bound,
            "splits_tried_energy_j": list(self.splits_tried),
            "stations": [p.as_dict() for p in self.plans],
            "policies": {k: run.summary(names) for k, run in self.runs.items()},
            "p_meet_aim": {
                k: {
                    "probability": a.probability,
                    "interval": [a.lower, a.upper],
                    "deadline_s": a.deadline_s,
                    "cycles": a.n_cycles,
                }
                for k, a in self.aim.items()
            },
            "n_cycles": self.n_cycles,
            "seed": self.seed,
            "solve_time_s": self.solve_time_s,
        }

    def format(self) -> str:
        """The result as text: stations, then the cycle time per policy."""
        lines = [
            f"line {self.line.name}: {self.line.n_stations} stations, t_aim = "
            f"{self.line.aim_s:.3f} s, t_d = {self.deadline_s:.3f} s (policy {self.policy}), "
            f"gamma = {self.line.gamma} split {self.split} (bound {self.line_gamma_bound:.5f}), "
            f"method {self.method}, cleaning {self.cleaning}",
            f"{'station':8} {'gamma_z':>9} {'status':>10} {'energy [kJ]':>12} "
            f"{'default [kJ]':>12} {'relative':>8}",
        ]
        for p in self.plans:
            lines.append(
                f"{p.name:8} {p.gamma:9.6f} {p.status:>10} {p.energy_j / 1e3:12.3f} "
                f"{p.default_energy_j / 1e3:12.3f} {p.relative_energy:8.3f}"
            )
        lines.append(
            f"line energy {self.energy_j / 1e3:.3f} kJ of {self.default_energy_j / 1e3:.3f} kJ "
            f"per cycle: relative {self.relative_energy:.3f}"
        )
        lines.append(
            f"{'policy':14} {'mean [s]':>9} {'var [s2]':>9} {'q95 [s]':>8} {'products/h':>10}"
        )
        for k, run in self.runs.items():
            lines.append(
                f"{k:14} {run.mean_s:9.3f} {run.variance_s2:9.4f} "
                f"{run.quantiles_s((0.95,))['q95']:8.3f} {run.throughput_per_h:10.2f}"
            )
        for k, a in self.aim.items():
            lines.append(
                f"P(every station within t_d), {k}: {a.probability:.4f} "
                f"[{a.lower:.4f}, {a.upper:.4f}] over {a.n_cycles} cycles"
            )
        return "\n".join(lines)


def even_split(gamma: float, n_stations: int) -> tuple[float, ...]:
    """γ_z = 1 − (1 − γ)/n for every station (the thesis's split)."""
    return tuple(1.0 - (1.0 - gamma) / n_stations for _ in range(n_stations))


def default_plan(ls: LineStation, deadline_s: float, gamma: float) -> StationPlan:
    """The unoptimised station: every d_i = d̲_i, zone orders of the minimum expected makespan."""
    view = ls.line_view(deadline_s, gamma)
    energy = view.energy_j({})
    return StationPlan(
        ls.name, gamma, deadline_s, "default", {}, minimum_makespan_orders(view), energy, energy
    )


def cleaning_bounds(ls: LineStation, gamma: float) -> list[tuple[float, float]]:
    """(v*, γ') pairs under which the Chapter 3 methods may time a station with discrete
    cleaning jumps C ∈ {v_l} (probabilities p_l).

    The normal approximation gives a jump of probability 0.05 the thin tail of a normal and
    so misses far more often than γ_z (on the chain line of the tests: 6 % instead of
    0.3 %). A bound that keeps the methods unchanged: keep the levels v_l ≤ v*, count the
    others as misses, q = Σ_{v_l > v*} p_l. As T' + v_l ≤ T' + v* for every kept level,

        P(X ≤ t_d) ≥ (1 − q)·P(T' + v* ≤ t_d),

    so P(T' + v* ≤ t_d) ≥ γ' = γ_z / (1 − q) is sufficient: the station is timed with the
    cleaning fixed at v* under γ'. Every v* with q < 1 − γ_z is a candidate (γ' < 1).
    A station without discrete cleaning gives [(0, γ_z)] with its cleaning left as it is.
    """
    c = ls.cleaning
    if not isinstance(c, DiscreteDuration):
        return [(math.nan, gamma)]
    out = []
    for v in sorted(set(c.values_s)):
        q = sum(p for w, p in zip(c.values_s, c.probabilities, strict=True) if w > v)
        if q < 1.0 - gamma:
            out.append((v, gamma / (1.0 - q)))
    return out


def optimise_station(
    ls: LineStation,
    deadline_s: float,
    gamma: float,
    method: str,
    default: StationPlan,
    cleaning: str = "bounded",
) -> StationPlan:
    """Station z by ``method`` under P(X_z ≤ t_d) ≥ γ_z; the default timing when infeasible.

    ``cleaning="normal"``: the cleaning jumps enter the method as they are (by their mean and
    variance in the normal approximation, the thesis). ``"bounded"``: discrete cleaning is
    bounded as :func:`cleaning_bounds` says; of its candidates the one with the least energy
    is kept. ``multiplier_j`` is then dE/d(log γ'), and as γ' = γ_z/(1−q)
    with q fixed, dE/d(log γ_z) too.
    """
    if cleaning not in CLEANING_MODELS:
        raise StationsError(f"cleaning: {cleaning!r} is not one of {', '.join(CLEANING_MODELS)}")
    best = None
    reasons = []
    levels = cleaning_bounds(ls, gamma) if cleaning == "bounded" else [(math.nan, gamma)]
    for level, g_eff in levels:
        if math.isnan(level):
            view = ls.line_view(deadline_s, gamma)
        else:
            fixed = dataclasses.replace(ls, setup_s=ls.setup_s + level, cleaning=None)
            view = fixed.line_view(deadline_s, g_eff)
        try:
            res = METHODS[method](view, deadline_s=deadline_s, gamma=g_eff, mc_samples=0)
        except InfeasibleError as e:
            reasons.append(str(e))
            continue
        if res.status != "optimal":
            reasons.append(res.message)
            continue
        if best is None or res.energy_j < best[0].energy_j:
            best = (res, level)
    if best is None:
        status = "infeasible" if not reasons or "probability" in reasons[-1] else "error"
        return _fallback(default, gamma, status, reasons[-1] if reasons else "no cleaning level")
    res, level = best
    timed = {op.id for op in ls.station.operations if op.is_timed}
    message = res.message + ("" if math.isnan(level) else f"; cleaning bounded at {level} s")
    return StationPlan(
        ls.name,
        gamma,
        deadline_s,
        "optimal",
        {k: v for k, v in res.durations_s.items() if k in timed},
        {z: tuple(k) for z, k in res.zone_orders.items()},
        res.energy_j,
        default.default_energy_j,
        float(res.details.get("chance_multiplier_j", 0.0)),
        message,
    )


def _fallback(default: StationPlan, gamma: float, status: str, message: str) -> StationPlan:
    return StationPlan(
        default.name,
        gamma,
        default.deadline_s,
        status,
        {},
        default.zone_orders,
        default.energy_j,
        default.energy_j,
        0.0,
        message,
    )


def energy_split_step(
    plans: tuple[StationPlan, ...], gamma: float, damping: float = 0.5
) -> tuple[float, ...]:
    """The next γ_z of the energy split from the current plans' multipliers (module docstring).

    Returns γ_z with Σ(1 − γ_z) = 1 − γ (to rounding): ε_z ∝ ε_z·m_z/γ_z, floored at
    ε·FLOOR_SHARE, geometrically damped (weight ``damping`` on the old split).
    """
    eps = 1.0 - gamma
    n = len(plans)
    old = np.array([1.0 - p.gamma for p in plans])
    weight = np.array(
        [
            p.multiplier_j * (1.0 - p.gamma) / p.gamma
            if p.status == "optimal" and math.isfinite(p.multiplier_j)
            else 0.0
            for p in plans
        ]
    )
    floor = eps * FLOOR_SHARE
    if weight.sum() <= 0:
        return tuple(p.gamma for p in plans)
    proposal = floor + (eps - n * floor) * weight / weight.sum()
    mixed = np.exp(damping * np.log(old) + (1.0 - damping) * np.log(proposal))
    mixed = np.maximum(mixed, floor)
    mixed = floor + (eps - n * floor) * (mixed - floor) / (mixed - floor).sum()
    return tuple(float(1.0 - e) for e in mixed)


def policy_deadline_s(line: Line, policy: int, default_runs: Mapping[str, LineRun]) -> float:
    """t_d: t^aim, raised by what the policy gains on the default line's mean (L299)."""
    if policy == 0:
        return line.aim_s
    gain = default_runs["default_p0"].mean_s - default_runs[f"default_p{policy}"].mean_s
    return line.aim_s + max(gain, 0.0)


def simulate_plans(
    line: Line, plans, n_cycles: int, seed: int, deadline_s: float
) -> tuple[np.ndarray, np.ndarray | None]:
    """X_{z,k} of every station under ``plans`` and T^outer per cycle (None: no outer part).

    Station z draws from its own stream of ``seed`` (SeedSequence(seed).spawn): the same
    seed gives the default and the optimised line the same stochastic parts.
    """
    streams = np.random.SeedSequence(seed).spawn(line.n_stations + 1)
    x = np.empty((line.n_stations, n_cycles))
    for z, (ls, plan) in enumerate(zip(line.stations, plans, strict=True)):
        view = ls.line_view(deadline_s, plan.gamma)
        x[z] = station_cycle_times_s(
            view, plan.zone_orders, plan.durations_s, n_cycles, np.random.default_rng(streams[z])
        )
    outer = None
    if line.outer is not None:
        outer = line.outer.sample_s(line.aim_s, np.random.default_rng(streams[-1]), n_cycles)
    return x, outer


def run_policies(line: Line, x: np.ndarray, prefix: str, outer=None) -> dict[str, LineRun]:
    """The line under every policy on the same station times."""
    return {
        f"{prefix}_p{p}": simulate_line(x, p, line.aim_s, line.buffers, outer) for p in POLICIES
    }


def optimise_line(
    line: Line,
    policy: int = 0,
    split: str = "even",
    method: str = DEFAULT_METHOD,
    n_cycles: int = DEFAULT_CYCLES,
    seed: int = 0,
    include_outer: bool = False,
    cleaning: str = "bounded",
    progress: Callable[[str], None] | None = None,
) -> LineResult:
    """Optimise every station of the line and check the line by simulation.

    Args:
        line: the line.
        policy: 0, 1 or 2: the policy whose cycle time sets t_d (module docstring).
        split: ``even`` or ``energy`` γ_z split.
        method: a stochastic method of :data:`stations.methods.METHODS`.
        n_cycles: simulated cycles of every check.
        seed: seed of every simulation.
        cleaning: ``bounded`` (keeps every γ_z, beyond the thesis) or ``normal`` (the
            thesis's normal approximation of the cleaning jumps, L141), module docstring.
        include_outer: simulate T^outer (the line's outer disturbances); the thesis's policy
            comparison (and Table 4.2, "minus outliers") leaves them out.
        progress: called with one line per step.

    Raises:
        StationsError: unknown policy, split, method or cleaning, or n_cycles < 2.
    """
    say = progress or (lambda _msg: None)
    if policy not in POLICIES:
        raise StationsError(f"policy: {policy!r} is not one of 0, 1, 2")
    if split not in SPLITS:
        raise StationsError(f"split: {split!r} is not one of {', '.join(SPLITS)}")
    if method not in STOCHASTIC_METHODS:
        raise StationsError(
            f"method: {method!r} is not a chance-constrained method "
            f"({', '.join(STOCHASTIC_METHODS)})"
        )
    if cleaning not in CLEANING_MODELS:
        raise StationsError(f"cleaning: {cleaning!r} is not one of {', '.join(CLEANING_MODELS)}")
    if n_cycles < 2:
        raise StationsError(f"n_cycles: {n_cycles} (need >= 2 for a variance)")
    t0 = time.perf_counter()
    gammas = even_split(line.gamma, line.n_stations)
    defaults = tuple(
        default_plan(ls, line.aim_s, g) for ls, g in zip(line.stations, gammas, strict=True)
    )
    x0, outer = simulate_plans(line, defaults, n_cycles, seed, line.aim_s)
    if not include_outer:
        outer = None
    runs = run_policies(line, x0, "default", outer)
    t_d = policy_deadline_s(line, policy, runs)
    say(
        f"line {line.name}: default P0 mean {runs['default_p0'].mean_s:.3f} s; "
        f"t_d = {t_d:.3f} s (policy {policy})"
    )
    defaults = tuple(dataclasses.replace(p, deadline_s=t_d) for p in defaults)

    def solve_all(gs) -> tuple[StationPlan, ...]:
        out = []
        for ls, g, d in zip(line.stations, gs, defaults, strict=True):
            plan = optimise_station(ls, t_d, g, method, d, cleaning)
            say(
                f"  {ls.name}: gamma_z {g:.6f} {plan.status} {plan.energy_j / 1e3:.2f} kJ "
                f"of {plan.default_energy_j / 1e3:.2f} kJ"
            )
            out.append(plan)
        return tuple(out)

    best = solve_all(gammas)
    tried = [sum(p.energy_j for p in best)]
    if split == "energy":
        current = best
        for _ in range(ENERGY_SPLIT_ROUNDS):
            nxt = energy_split_step(current, line.gamma)
            if np.allclose(nxt, [p.gamma for p in current], rtol=0, atol=1e-12):
                break
            current = solve_all(nxt)
            tried.append(sum(p.energy_j for p in current))
            if tried[-1] < sum(p.energy_j for p in best):
                best = current
    x1, _ = simulate_plans(line, best, n_cycles, seed, t_d)
    runs.update(run_policies(line, x1, "optimised", outer))
    order = [
        "default_p0",
        "optimised_p0",
        "optimised_p1",
        "optimised_p2",
        "default_p1",
        "default_p2",
    ]
    runs = {k: runs[k] for k in order}
    aim = {"optimised": aim_probability(x1, t_d), "default": aim_probability(x0, t_d)}
    return LineResult(
        line=line,
        policy=policy,
        split=split,
        method=method,
        cleaning=cleaning,
        deadline_s=t_d,
        plans=best,
        defaults=defaults,
        runs=runs,
        aim=aim,
        splits_tried=tuple(tried),
        n_cycles=n_cycles,
        seed=seed,
        solve_time_s=time.perf_counter() - t0,
    )
