"""The experiment of thesis §5.3 "Initial Example" (Paper D): online against offline timing.

On a station of the §4.1 type with stochastic weld and move times and a fixed operation
order, simulate many cycles with the controller :class:`stations.online.OnlineTimer`
re-solving n_opt times per cycle (Δt = t_d / n_opt) or after every completion, and report

1. relative energy (mean cycle energy / energy at d = d̲) against the simulated probability
   of meeting the deadline, per n_opt and γ (Fig. 5.2);
2. the online gain 1 − E_online / E_offline against a scale on the variances of E_i;
3. the makespan variance against n_opt.

Every setting runs on the same realised cycles (common random numbers), drawn from one seed.

The station: B1 (``assets/stations/b1.json``, the Paper B stand-in of the §4.1 type: welds
E_i ~ U(1.25, 1.55) s) with stochastic moves added, E_i ~ N(0, (MOVE_STD_FRACTION·d̲_i)²).
The deadline is t_d,0 + DEADLINE_OFFSET_S, t_d,0 the 99.5 % quantile of the unoptimised
makespan (as in Paper B, :func:`stations.apps.paper_b.initial_deadline_s`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from robots.assets import ASSETS_DIR
from stations.apps.paper_b import initial_deadline_s
from stations.errors import StationsError
from stations.formats.station_file import load_station
from stations.model.stochastic import NormalDuration, UniformDuration
from stations.online.controller import default_zone_orders
from stations.online.simulator import TimerSettings, draw_deviations_s, run_cycles

if TYPE_CHECKING:
    from stations.model.station import Station

#: σ of a move's E_i as a fraction of d̲_i. Estimated: thesis §2.3 says moves vary little
#: ("a robot movement typically doesn't have much variation"); 5 % of a 1 s move is 50 ms,
#: a third of the weld spread.
MOVE_STD_FRACTION = 0.05
#: t_d − t_d,0 [s]: one second of deadline beyond the unoptimised 99.5 % quantile (within the
#: range of Fig. 4.6).
DEADLINE_OFFSET_S = 1.0
#: n_opt of Fig. 5.2; None is "after every completion" (Paper E's rule).
DEFAULT_N_OPT: tuple[int | None, ...] = (1, 2, 4, 8, 16, None)
DEFAULT_GAMMAS = (0.95, 0.99)
#: Variance scales of the online-gain scan and the n_opt used there.
DEFAULT_VARIANCE_SCALES = (0.25, 0.5, 1.0, 2.0, 4.0)
SCAN_N_OPT = 8
#: Confidence of the reported Wilson lower limits of P(T ≤ t_d).
CONFIDENCE = 0.95


def paper_d_station(variance_scale: float = 1.0) -> Station:
    """B1 with stochastic moves, every Var[E_i] times ``variance_scale`` (means kept)."""
    base = load_station(ASSETS_DIR / "stations" / "b1.json")
    station = dataclasses.replace(with_stochastic_moves(base), name="B1-D")
    return scale_variances(station, variance_scale)


def with_stochastic_moves(station: Station) -> Station:
    """A copy whose deterministic moves get E_i ~ N(0, (MOVE_STD_FRACTION·d̲_i)²)."""
    ops = [
        dataclasses.replace(op, stochastic=NormalDuration(0.0, MOVE_STD_FRACTION * op.d_min_s))
        if op.kind == "move" and op.stochastic is None
        else op
        for op in station.operations
    ]
    return dataclasses.replace(station, operations=tuple(ops))


def scale_variances(station: Station, scale: float) -> Station:
    """A copy with every Var[E_i] times ``scale`` and every E[E_i] kept (normal, uniform)."""
    if not (scale >= 0 and math.isfinite(scale)):
        raise StationsError(f"variance_scale: {scale!r} (need a finite value >= 0)")
    root = math.sqrt(scale)
    ops = []
    for op in station.operations:
        e = op.stochastic
        if isinstance(e, NormalDuration):
            e = NormalDuration(e.mean_s, root * e.std_s)
        elif isinstance(e, UniformDuration):
            half = 0.5 * (e.high_s - e.low_s) * root
            e = UniformDuration(e.mean - half, e.mean + half)
        elif e is not None:
            raise StationsError(f"variance scan: cannot scale {type(e).__name__} of {op.id!r}")
        ops.append(dataclasses.replace(op, stochastic=e))
    return dataclasses.replace(station, operations=tuple(ops))


def label(n_opt: int | None) -> str:
    return "every completion" if n_opt is None else f"n_opt = {n_opt}"


def settings_for(
    station: Station, gamma: float, deadline_s: float, n_opt: int | None, budget_s: float | None
) -> TimerSettings:
    orders = default_zone_orders(station)
    if n_opt is None:
        return TimerSettings(gamma, orders, deadline_s, 1, "completion", budget_s)
    return TimerSettings(gamma, orders, deadline_s, int(n_opt), "interval", budget_s)


def run_setting(
    station: Station,
    settings: TimerSettings,
    deviations: Any,
    unoptimised_energy_j: float,
    workers: int,
) -> dict[str, Any]:
    """One row of the report: simulate the cycles and summarise them."""
    batch = run_cycles(station, settings, deviations, workers)
    return {
        "n_opt": None if settings.trigger == "completion" else settings.n_opt,
        "gamma": settings.gamma,
        **batch.summary(settings.deadline_s, unoptimised_energy_j, CONFIDENCE),
    }


def run_paper_d(
    cycles: int = 200,
    n_opts: Sequence[int | None] = DEFAULT_N_OPT,
    gammas: Sequence[float] = DEFAULT_GAMMAS,
    variance_scales: Sequence[float] = DEFAULT_VARIANCE_SCALES,
    seed: int = 0,
    workers: int = 2,
    solve_budget_s: float | None = None,
    station: Station | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run the experiment; returns the report (``runs``, ``variance_scan`` and settings).

    Args:
        cycles: simulated cycles per setting (the same cycles for every setting).
        n_opts: re-solves per cycle; None: after every completion.
        gammas: γ of every controller.
        variance_scales: scales on every Var[E_i] of the gain scan (at γ = gammas[-1],
            n_opt = SCAN_N_OPT against n_opt = 1).
        seed: seed of t_d,0 (``seed``) and of the cycles (``seed + 1``).
        workers: processes for the controlled cycles.
        solve_budget_s: IPOPT's wall-time limit per re-solve [s]; None (default): none, so
            that the results do not depend on the machine's load (the seed fixes them).
        station: the station at variance scale 1 (default :func:`paper_d_station`); the scan
            scales it like :func:`paper_d_station` does.
    """
    say = progress or (lambda _msg: None)
    st = paper_d_station() if station is None else station
    t_d0 = initial_deadline_s(st, 100_000, seed)
    t_d = t_d0 + DEADLINE_OFFSET_S
    energy0 = st.energy_j({})
    say(f"{st.name}: t_d,0 = {t_d0:.3f} s, t_d = {t_d:.3f} s, E(d_min) = {energy0 / 1e3:.1f} kJ")
    deviations = draw_deviations_s(st, cycles, seed + 1)
    runs = []
    for gamma in gammas:
        for n_opt in n_opts:
            row = run_setting(
                st,
                settings_for(st, gamma, t_d, n_opt, solve_budget_s),
                deviations,
                energy0,
                workers,
            )
            runs.append(row)
            say(
                f"gamma = {gamma}, {label(n_opt)}: relative energy {row['relative_energy']:.4f}, "
                f"P(T <= t_d) = {row['p_meet']:.4f} (>= {row['p_meet_lower']:.4f}), "
                f"Var T = {row['makespan_variance_s2']:.4f} s^2 [{row['wall_time_s']:.0f} s]"
            )
    scan = []
    gamma = gammas[-1]
    for scale in variance_scales:
        scaled = scale_variances(st, scale)
        dev = draw_deviations_s(scaled, cycles, seed + 1)
        off = run_setting(scaled, settings_for(scaled, gamma, t_d, 1, None), dev, energy0, 1)
        on = run_setting(
            scaled,
            settings_for(scaled, gamma, t_d, SCAN_N_OPT, solve_budget_s),
            dev,
            energy0,
            workers,
        )
        gain = 1.0 - on["energy_j"] / off["energy_j"]
        scan.append(
            {
                "variance_scale": scale,
                "online_gain": gain,
                "offline_relative_energy": off["relative_energy"],
                "online_relative_energy": on["relative_energy"],
                "offline_p_meet": off["p_meet"],
                "online_p_meet": on["p_meet"],
            }
        )
        say(f"variance x{scale}: online gain {100 * gain:.2f} % (n_opt = {SCAN_N_OPT})")
    return {
        "station": st.name,
        "initial_deadline_s": t_d0,
        "deadline_s": t_d,
        "unoptimised_energy_j": energy0,
        "move_std_fraction": MOVE_STD_FRACTION,
        "seed": seed,
        "confidence": CONFIDENCE,
        "runs": runs,
        "variance_scan": scan,
        "scan_gamma": gamma,
        "scan_n_opt": SCAN_N_OPT,
    }


@dataclass(frozen=True)
class Shape:
    """The thesis's qualitative claims, checked on a report."""

    energy_non_increasing: bool
    diminishing_steps: bool
    gain_grows_with_variance: bool
    variance_falls: bool


def check_shape(report: dict[str, Any], gamma: float) -> Shape:
    """The thesis's claims on the runs at one γ, in the order of ``report["runs"]``.

    Energy non-increasing along the runs; diminishing steps between consecutive integer
    n_opt (the doublings 1, 2, 4 …; "every completion" re-solves ~80 times per cycle and is
    no next doubling); the gain growing with the variance scale; the makespan variance
    falling along the runs. Monte Carlo noise: 1e-4 of E(d̲) on energies and gains (the
    common random numbers make differences far more precise than the levels), 5 % on
    variances (200 cycles: their sampling error is ~10 %, but common cycles correlate them).
    """
    rows = [r for r in report["runs"] if r["gamma"] == gamma]
    e = [r["relative_energy"] for r in rows]
    v = [r["makespan_variance_s2"] for r in rows]
    steps = [a - b for a, b in zip(e[:-1], e[1:], strict=True)]
    doubling = [r["relative_energy"] for r in rows if r["n_opt"] is not None]
    d_steps = [a - b for a, b in zip(doubling[:-1], doubling[1:], strict=True)]
    g = [s["online_gain"] for s in report["variance_scan"]]
    return Shape(
        all(s >= -1e-4 for s in steps),
        all(b <= a + 1e-4 for a, b in zip(d_steps[:-1], d_steps[1:], strict=True)),
        all(b >= a - 1e-4 for a, b in zip(g[:-1], g[1:], strict=True)),
        all(b <= a * 1.05 for a, b in zip(v[:-1], v[1:], strict=True)),
    )


def format_report(report: dict[str, Any]) -> str:
    """The report as a text table: one line per run, then the variance scan and the shape."""
    lines = [
        f"{report['station']}: t_d = {report['deadline_s']:.3f} s (t_d,0 + {DEADLINE_OFFSET_S} s), "
        f"energy at d_min {report['unoptimised_energy_j'] / 1e3:.1f} kJ",
        f"{'gamma':>6} {'trigger':>17} {'E/E(d_min)':>10} {'P_meet':>7} {'Wilson 95%':>17} "
        f"{'Var T [s2]':>10} {'solves':>6} {'ms/solve':>8} {'kept':>5} {'cycles':>6}",
    ]
    for r in report["runs"]:
        ms = "—" if r["mean_solve_time_s"] is None else f"{1e3 * r['mean_solve_time_s']:.1f}"
        lines.append(
            f"{r['gamma']:6.3f} {label(r['n_opt']):>17} {r['relative_energy']:10.4f} "
            f"{r['p_meet']:7.4f} [{r['p_meet_lower']:.4f}, {r['p_meet_upper']:.4f}] "
            f"{r['makespan_variance_s2']:10.4f} {r['resolves_per_cycle']:6.1f} {ms:>8} "
            f"{r['failed_resolves']:5d} {r['cycles']:6d}"
        )
    lines.append(
        f"online gain (n_opt = {report['scan_n_opt']} vs 1, gamma = {report['scan_gamma']}) "
        "against the scale on Var[E_i]:"
    )
    for s in report["variance_scan"]:
        lines.append(f"  x{s['variance_scale']:<5g} {100 * s['online_gain']:6.2f} %")
    if "shape" in report:
        lines.append("shape: " + ", ".join(f"{k} {v}" for k, v in report["shape"].items()))
    return "\n".join(lines)
