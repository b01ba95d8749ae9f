"""The experiment of thesis §4.2 (Paper B): energy and probability against the deadline.

For each stochastic station:

1. t_d,0 = the 99.5 % quantile of the unoptimised makespan: all d_i = d̲_i, zone orders of
   the minimum expected makespan (the orders a well-programmed station runs in), from a
   Monte Carlo simulation.
2. For a series of deadlines t_d ≥ t_d,0, optimise at γ = 0.99 with each stochastic method
   (normal approximation with the orders of mean, of makespan, and the complete method).
3. Simulate every optimum by Monte Carlo: P(T ≤ t_d) with its Wilson interval.

The result is a table (energy, reduction against the unoptimised energy, simulated
probability) that :mod:`stations.plots.experiment` draws as Fig. 4.6 a and b.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from robots.assets import ASSETS_DIR
from stations.errors import InfeasibleError, StationsError
from stations.methods import METHODS, STOCHASTIC_METHODS
from stations.model.montecarlo import simulate_station
from stations.optimize.cpsat import minimum_makespan_orders
from stations.optimize.mean import solve_mean

if TYPE_CHECKING:
    from stations.model.station import Station

#: Quantile of the unoptimised makespan that defines t_d,0 (thesis §4.2: "met 99.5 % of the time").
INITIAL_QUANTILE = 0.995


def unoptimised_zone_orders(station: Station) -> dict[str, tuple[str, ...]]:
    """Zone orders of the unoptimised station: the minimum expected makespan at d = d̲.

    The ``makespan`` method's orders (exact branch and bound), the same that
    ``makespan+normal`` uses, so that t_d,0 and that method see one and the same order.
    """
    return minimum_makespan_orders(station)


def initial_deadline_s(station: Station, n_samples: int = 100_000, seed: int = 0) -> float:
    """t_d,0: the 99.5 % quantile of the unoptimised makespan (all d = d̲) [s]."""
    samples = simulate_station(station, unoptimised_zone_orders(station), None, n_samples, seed)
    return samples.quantile(INITIAL_QUANTILE)


#: Deadline offsets t_d − t_d,0 [s] of the default series (Fig. 4.6 spans a few seconds).
DEFAULT_DEADLINE_OFFSETS_S = (0.0, 0.5, 1.0, 2.0, 3.0, 4.0)
#: Methods of Fig. 4.6, plus the deterministic mean method for contrast.
DEFAULT_METHODS = ("mean", "mean+normal", "makespan+normal", "complete")
GAMMA = 0.99  # thesis §4.2


@dataclass(frozen=True)
class ExperimentRow:
    """One optimisation (or the unoptimised station) at one deadline.

    Attributes:
        station: station name.
        method: method name, or ``"unoptimised"`` (all d = d̲, makespan orders).
        deadline_s: t_d [s]; offset_s: t_d − t_d,0 [s].
        status: the result's status, or ``"infeasible"``.
        energy_j: Σ g_i(d_i) [J] (nan when infeasible).
        reduction: 1 − energy / unoptimised energy.
        mc_probability, mc_lower, mc_upper: simulated P(T ≤ t_d) and its Wilson 95 % interval.
        normal_probability: the normal approximation's prediction (nan for mean/unoptimised).
        solve_time_s: wall time of the method [s].
        zone_orders: the orders used.
    """

    station: str
    method: str
    deadline_s: float
    offset_s: float
    status: str
    energy_j: float
    reduction: float
    mc_probability: float
    mc_lower: float
    mc_upper: float
    normal_probability: float
    solve_time_s: float
    zone_orders: dict = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        d = dict(self.__dict__)
        d["zone_orders"] = {z: list(k) for z, k in self.zone_orders.items()}
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d.items()}


@dataclass(frozen=True)
class StationSummary:
    """What is fixed per station: t_d,0 and the unoptimised energy."""

    station: str
    initial_deadline_s: float
    unoptimised_energy_j: float
    n_operations: int
    zone_orders: dict


@dataclass(frozen=True)
class ExperimentTable:
    """All rows of the §4.2 experiment, with the settings that produced them."""

    rows: tuple[ExperimentRow, ...]
    stations: tuple[StationSummary, ...]
    gamma: float
    mc_samples: int
    seed: int
    offsets_s: tuple[float, ...]

    def reduction_at_smallest_deadline(self, method: str) -> dict[str, float]:
        """Energy reduction per station at t_d = t_d,0 for one method."""
        out = {}
        for s in self.stations:
            rows = [r for r in self.rows if r.station == s.station and r.method == method]
            if rows:
                out[s.station] = min(rows, key=lambda r: r.offset_s).reduction
        return out

    def format(self) -> str:
        """The table as text, one line per row."""
        head = (
            f"{'station':8} {'method':16} {'t_d [s]':>8} {'+[s]':>5} {'energy [kJ]':>11} "
            f"{'saved':>6} {'P_mc':>7} {'95% interval':>17} {'P_normal':>8} {'time [s]':>8}"
        )
        lines = [head]
        for r in self.rows:
            energy = "—" if math.isnan(r.energy_j) else f"{r.energy_j / 1e3:.2f}"
            saved = "—" if math.isnan(r.reduction) else f"{100 * r.reduction:.1f}%"
            p = "—" if math.isnan(r.mc_probability) else f"{r.mc_probability:.4f}"
            ci = "" if math.isnan(r.mc_lower) else f"[{r.mc_lower:.4f}, {r.mc_upper:.4f}]"
            pn = "—" if math.isnan(r.normal_probability) else f"{r.normal_probability:.4f}"
            lines.append(
                f"{r.station:8} {r.method:16} {r.deadline_s:8.3f} {r.offset_s:5.1f} {energy:>11} "
                f"{saved:>6} {p:>7} {ci:>17} {pn:>8} {r.solve_time_s:8.2f}"
            )
        return "\n".join(lines)

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "gamma": self.gamma,
            "mc_samples": self.mc_samples,
            "seed": self.seed,
            "offsets_s": list(self.offsets_s),
            "stations": [
                {**s.__dict__, "zone_orders": {z: list(k) for z, k in s.zone_orders.items()}}
                for s in self.stations
            ],
            "rows": [r.as_dict() for r in self.rows],
        }


def _method_functions() -> dict[str, Callable]:

    return {
        "mean": lambda st, gamma, deadline_s, mc_samples, mc_seed: solve_mean(st, deadline_s),
        **{name: METHODS[name] for name in STOCHASTIC_METHODS},
    }


def run_paper_b(
    stations: Sequence[Station],
    offsets_s: Sequence[float] = DEFAULT_DEADLINE_OFFSETS_S,
    methods: Sequence[str] = DEFAULT_METHODS,
    gamma: float = GAMMA,
    mc_samples: int = 100_000,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> ExperimentTable:
    """Run the experiment of §4.2 on each station.

    Args:
        stations: the stochastic stations (B1–B3).
        offsets_s: t_d − t_d,0 of every deadline [s], ≥ 0.
        methods: method names (``mean`` and the stochastic methods of stations.chance.methods).
        gamma: γ of every optimisation.
        mc_samples: Monte Carlo cycles of t_d,0 and of every check.
        seed: seed of every simulation (t_d,0 with ``seed``, checks with ``seed + 1``: the
            check never reuses the draws that set the deadline).
        progress: called with one line per step (the CLI prints it on stderr).
    """
    say = progress or (lambda _msg: None)
    funcs = _method_functions()
    unknown = [m for m in methods if m not in funcs]
    if unknown:
        raise StationsError(f"method {unknown[0]!r} unknown; methods are {', '.join(funcs)}")
    if any(o < 0 for o in offsets_s):
        raise StationsError(
            f"offsets_s: {list(offsets_s)} has a negative offset (need t_d >= t_d,0)"
        )
    rows: list[ExperimentRow] = []
    summaries: list[StationSummary] = []
    for station in stations:
        t0 = time.perf_counter()
        orders0 = unoptimised_zone_orders(station)
        samples0 = simulate_station(station, orders0, None, mc_samples, seed)
        t_d0 = samples0.quantile(INITIAL_QUANTILE)
        energy0 = station.energy_j({})
        summaries.append(
            StationSummary(station.name, t_d0, energy0, len(station.operations), orders0)
        )
        say(f"{station.name}: t_d,0 = {t_d0:.3f} s, unoptimised energy {energy0 / 1e3:.1f} kJ")
        for offset in offsets_s:
            t_d = t_d0 + float(offset)
            check0 = simulate_station(station, orders0, None, mc_samples, seed + 1)
            est0 = check0.probability_within(t_d)
            rows.append(
                ExperimentRow(
                    station.name,
                    "unoptimised",
                    t_d,
                    float(offset),
                    "fixed",
                    energy0,
                    0.0,
                    est0.probability,
                    est0.lower,
                    est0.upper,
                    math.nan,
                    0.0,
                    orders0,
                )
            )
            for method in methods:
                row, line = _method_row(
                    station,
                    method,
                    funcs[method],
                    t_d,
                    float(offset),
                    energy0,
                    gamma,
                    mc_samples,
                    seed + 1,
                )
                rows.append(row)
                say(line)
        say(f"{station.name}: done in {time.perf_counter() - t0:.0f} s")
    return ExperimentTable(tuple(rows), tuple(summaries), gamma, mc_samples, seed, tuple(offsets_s))


def _method_row(
    station: Station,
    method: str,
    func: Callable[..., Any],
    t_d: float,
    offset_s: float,
    energy0_j: float,
    gamma: float,
    mc_samples: int,
    mc_seed: int,
) -> tuple[ExperimentRow, str]:
    """One method at one deadline: its row of the table and the progress line."""
    t1 = time.perf_counter()
    try:
        res = func(station, gamma=gamma, deadline_s=t_d, mc_samples=mc_samples, mc_seed=mc_seed)
    except InfeasibleError as e:
        row = ExperimentRow(
            station.name,
            method,
            t_d,
            offset_s,
            "infeasible",
            math.nan,
            math.nan,
            math.nan,
            math.nan,
            math.nan,
            math.nan,
            time.perf_counter() - t1,
        )
        return row, f"{station.name} t_d = {t_d:.3f} s {method}: infeasible ({e})"
    if "mc_probability" in res.details:
        p = res.details["mc_probability"]
        lo, hi = res.details["mc_interval"]
    else:  # the deterministic mean method: check it the same way
        est = simulate_station(
            station, res.zone_orders, res.durations_s, mc_samples, mc_seed
        ).probability_within(t_d)
        p, lo, hi = est.probability, est.lower, est.upper
    energy = res.energy_j
    row = ExperimentRow(
        station.name,
        method,
        t_d,
        offset_s,
        res.status,
        energy,
        1.0 - energy / energy0_j,
        p,
        lo,
        hi,
        float(res.details.get("normal_probability", math.nan)),
        time.perf_counter() - t1,
        {z: tuple(k) for z, k in res.zone_orders.items()},
    )
    line = (
        f"{station.name} t_d = {t_d:.3f} s {method}: {energy / 1e3:.2f} kJ "
        f"({100 * (1 - energy / energy0_j):.1f} % saved), P_mc = {p:.4f} "
        f"[{time.perf_counter() - t1:.1f} s]"
    )
    return row, line


def paper_b_station_paths() -> list:
    """assets/stations/station_b1.json … station_b3.json: Paper B's three stations from
    Station B's physics (``scripts/make_paper_b_stations.py --physics``)."""
    root = ASSETS_DIR / "stations"
    return [root / f"station_b{k}.json" for k in (1, 2, 3)]
