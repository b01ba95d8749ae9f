"""A peak-power cap (stations/optimize/peak.py): the cap forces two robots apart in time,
the capped optimum equals a brute force over the two schedules' shapes, and it never costs
less energy than the uncapped optimum of the same solver."""

from __future__ import annotations

import numpy as np
import pytest

from sigfit.peak import PeakPower
from stations.errors import InfeasibleError, StationsError
from stations.formats.station_file import station_from_dict, station_to_dict
from stations.model.energy import Exp2Signature
from stations.model.station import Operation, Station
from stations.optimize import peak
from stations.optimize.mean import solve_mean
from stations.optimize.peak import CAP_MARGIN, PeakModel, modelled_peak_w, solve_peak

SIG = Exp2Signature((2000.0, -2.0, 20.0, 1.0), 1.0, 3.0)  # energy minimum at ln(200)/3 = 1.77 s
PEAK = PeakPower((1000.0, 0.0, 2000.0, 0.0), 1.0, 1.0, 3.0, standstill_power_w=100.0)
DEADLINE_S = 3.2


def two_robot_station(with_peak: bool = True) -> Station:
    """R1 and R2, one move each, no shared zone: nothing but a peak cap keeps them apart."""
    peak = PEAK if with_peak else None
    ops = (
        Operation("a", "R1", "move", 1.0, 3.0, SIG, peak_power=peak),
        Operation("b", "R2", "move", 1.0, 3.0, SIG, peak_power=peak),
    )
    return Station("two", DEADLINE_S, 1.0, ("R1", "R2"), (), ops)


def _overlap_s(result) -> float:
    s, d = result.starts_s, result.durations_s
    return min(s["a"] + d["a"], s["b"] + d["b"]) - max(s["a"], s["b"])


def _brute_force(cap_w: float) -> float:
    """The capped optimum by a dense grid, independently of the optimiser: either the two
    moves overlap (p̂(d_a) + p̂(d_b) ≤ cap) or they run one after the other
    (d_a + d_b ≤ t_d, each p̂ + the other's standstill ≤ cap)."""
    d = np.linspace(1.0, 3.0, 4001)
    g, p = SIG.energy_j(d), PEAK.power_w(d)
    H = PEAK.standstill_power_w
    da, db = d[:, None], d[None, :]
    e = g[:, None] + g[None, :]
    overlap = p[:, None] + p[None, :] <= cap_w
    apart = (da + db <= DEADLINE_S) & (p[:, None] + H <= cap_w) & (p[None, :] + H <= cap_w)
    return float(np.min(np.where(overlap | apart, e, np.inf)))


def test_cap_forces_the_robots_apart():
    station = two_robot_station()
    free = solve_mean(station)
    assert _overlap_s(free) > 1.0  # without a cap both move at once (earliest starts)
    free_peak = modelled_peak_w(station, free.durations_s, free.starts_s)
    cap = 2500.0
    assert free_peak > cap  # so the cap binds: 2·(1000 + 2000/1.77²) ≈ 3280 W
    capped = solve_peak(station, cap_w=cap)
    assert capped.status == "optimal" and capped.check().ok
    assert _overlap_s(capped) <= 1e-9  # the check's tolerance [s]
    # the modelled peak, evaluated again from the schedule alone, stays below the cap
    assert modelled_peak_w(station, capped.durations_s, capped.starts_s) <= cap
    assert capped.details["peak_bound_w"] <= cap
    # same solver (BONMIN) on a smaller feasible set: never cheaper; the gap is real here
    assert capped.energy_j >= free.energy_j * (1 - 1e-9)
    # the brute force on a 0.5 ms grid: within what the grid resolves (g' ≤ 10 J/s there)
    assert capped.energy_j == pytest.approx(_brute_force(cap), abs=0.02)
    assert capped.bound <= capped.objective


def test_peak_objective_finds_the_known_least_peak():
    """Apart, each move at t_d/2 = 1.6 s: P = p̂(1.6) + H = 1000 + 2000/1.6² + 100 W, below
    the best overlapping one, 2·p̂(3) = 2444 W."""
    result = solve_peak(two_robot_station(), objective="peak")
    expected = 1000.0 + 2000.0 / 1.6**2 + 100.0
    assert result.objective == pytest.approx(expected, rel=1e-5)  # IPOPT tolerances
    assert result.objective_unit == "W"


def test_infeasible_cap_names_cap_and_least_bound():
    with pytest.raises(InfeasibleError, match=r"peak cap 1500 W .* bound 1881\.2"):
        solve_peak(two_robot_station(), cap_w=1500.0)


def test_weighted_objective_spans_energy_and_peak():
    station = two_robot_station()
    free = solve_mean(station)
    cheap = solve_peak(station, objective="weighted", weight_j_per_w=0.0)
    assert cheap.energy_j == pytest.approx(free.energy_j, rel=1e-6)
    steep = solve_peak(station, objective="weighted", weight_j_per_w=100.0)
    least = solve_peak(station, objective="peak")
    # at 100 J/W the peak term dominates: the least peak, to the solver tolerance
    assert steep.details["peak_bound_w"] == pytest.approx(least.objective, rel=1e-4)


def test_moves_without_peak_are_refused_by_name():
    with pytest.raises(StationsError, match="moves a, b have no peak-power signature"):
        PeakModel.of(two_robot_station(with_peak=False))


def test_station_file_keeps_peak_power():
    back = station_from_dict(station_to_dict(two_robot_station()))
    assert back.operations[0].peak_power == PEAK
    raw = station_to_dict(two_robot_station())
    raw["operations"][0]["peak_power"]["coefficients_w"] = [1.0, -2.0, 0.0, 0.0]
    with pytest.raises(StationsError, match=r"operations\[0\]\.peak_power\.coefficients_w"):
        station_from_dict(raw)


def test_fixed_structure_is_a_sound_restriction():
    """structure fixed keeps the uncapped optimum's overlaps (here: both moves at once), so
    under the cap both must slow down together: feasible and below the cap, never cheaper than
    the exact optimum, and its bound (the uncapped optimum's) is below both."""
    station = two_robot_station()
    cap = 2500.0
    exact = solve_peak(station, cap_w=cap, structure="exact")
    fixed = solve_peak(station, cap_w=cap, structure="fixed")
    assert fixed.status == "limit" and fixed.check().ok
    assert _overlap_s(fixed) > 1.0  # the reference's overlap is kept
    assert modelled_peak_w(station, fixed.durations_s, fixed.starts_s) <= cap
    # overlapping, p̂(d_a) + p̂(d_b) ≤ cap binds: 2·(1000 + 2000/d²) = 2500 at d ≈ 2.83 s, the
    # solver's cap being cap·(1 − CAP_MARGIN) (IPOPT tolerances: 1e-6 relative)
    d_bind = np.sqrt(4000.0 / (cap * (1.0 - CAP_MARGIN) - 2000.0))
    assert fixed.durations_s["a"] == pytest.approx(d_bind, rel=1e-6)
    assert fixed.energy_j >= exact.energy_j
    assert fixed.bound <= exact.energy_j <= fixed.objective


def test_a_false_infeasible_report_returns_the_least_peak_schedule(monkeypatch):
    # IPOPT's infeasibility test is local: if it calls a capped problem infeasible while the
    # least-peak schedule meets the cap, that schedule (feasible, not proven optimal) comes back
    # instead of an error naming a bound below the cap.
    station = two_robot_station()
    real = peak.solve_peak_problem
    calls = []

    def first_call_infeasible(problem, t0=None):
        calls.append(problem.objective)
        if len(calls) == 1:
            raise InfeasibleError("peak: the solver reports the capped problem infeasible")
        return real(problem, t0)

    monkeypatch.setattr(peak, "solve_peak_problem", first_call_infeasible)
    result = peak.solve_peak(station, cap_w=2500.0)
    assert calls == ["energy", "peak"]
    assert result.status == "limit" and result.check().ok
    assert modelled_peak_w(station, result.durations_s, result.starts_s) <= 2500.0
    assert result.objective_unit == "J" and result.objective == result.energy_j
    # never cheaper than the true capped optimum (same cap, solved without the false report)
    assert result.energy_j >= real(peak.build_peak(station, cap_w=2500.0)).energy_j * (1 - 1e-9)
