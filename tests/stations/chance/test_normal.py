"""The normal method: known optimum of a chain, CasADi = numpy moments, infeasible deadlines."""

from __future__ import annotations

import casadi
import numpy as np
import pytest
from scipy import stats

from stations.chance.normal import (
    THETA_FLOOR_S,
    build_normal_timing,
    deadline_probability,
    solve_normal_timing,
    station_moments,
    station_variances_s2,
)
from stations.chance.normal_moments import normal_moments
from stations.errors import InfeasibleError, StationsError
from stations.formats.station_file import load_station
from stations.model.energy import Exp2Signature
from stations.model.graph import graph_of
from stations.model.montecarlo import simulate_station
from stations.model.station import Operation, Station
from stations.model.stochastic import NormalDuration, UniformDuration
from tests.stations.problems import SYNTHETIC_B_PATHS

SIG = Exp2Signature((3000.0 * np.exp(2.0), -2.0, 300.0 * np.exp(-0.5), 0.5), 1.0, 3.0)
WELD = NormalDuration(1.4, 0.1)


def chain_station(n_moves: int = 4) -> Station:
    ops = []
    for k in range(n_moves):
        ops.append(Operation(f"m{k}", "R1", "move", 1.0, None, SIG))
        ops.append(Operation(f"w{k}", "R1", "process", 0.0, None, None, (), WELD))
    return Station("chain", 20.0, 0.99, ("R1",), (), tuple(ops))


@pytest.mark.parametrize("tail", ["product", "clark"])
def test_chain_optimum_is_known(tail):
    # One robot, identical convex signatures, normal welds: T ~ N(sum d + 4*1.4, 4*0.1^2)
    # exactly, so the chance constraint is sum d <= t_d - 5.6 - z*0.2 and, by symmetry and
    # convexity, the optimum spreads that budget equally (when it lies inside [1, 3] s).
    station = chain_station()
    t_d = 12.0
    z = stats.norm.ppf(0.99)
    # sigma_T: the 1 ms smoothing floor enters once per sink/max: sqrt(0.04 + 1e-6)
    sd = np.sqrt(4 * 0.1**2 + THETA_FLOOR_S**2)
    budget = t_d - 4 * 1.4 - z * sd
    sol = solve_normal_timing(build_normal_timing(station, {}, 0.99, t_d, tail=tail))
    assert sol.success
    d = np.array([sol.durations_s[f"m{k}"] for k in range(4)])
    # IPOPT tol 1e-9: durations agree to 1e-6 s
    np.testing.assert_allclose(d, budget / 4, atol=1e-6)
    assert sol.normal_probability == pytest.approx(0.99, abs=1e-6)
    # The true makespan is exactly normal: Monte Carlo must bracket 0.99
    est = simulate_station(station, {}, sol.durations_s, 200_000, seed=3).probability_within(t_d)
    assert est.lower <= 0.99 <= est.upper


def test_casadi_moments_are_the_numpy_moments(rng):
    # The optimiser's symbolic constraint and the numerical check evaluate the same formulas.
    station = load_station(SYNTHETIC_B_PATHS[1])
    orders = {
        "Z1": ("R1_m2", "R2_m2"),
        "Z2": ("R3_m1", "R2_m5"),
        "Z3": ("R4_m1", "R3_m4"),
        "Z4": ("R1_m5", "R4_m4"),
    }
    graph = graph_of(station, orders)
    timed = [k for k, op in enumerate(station.operations) if op.is_timed]
    x = casadi.SX.sym("d", len(timed))
    mean_d = list(station.expected_durations_s())
    for j, k in enumerate(timed):
        mean_d[k] = x[j] + station.operations[k].mean_extra_s
    mom = normal_moments(graph, mean_d, list(station_variances_s2(station)), THETA_FLOOR_S)
    t_d = station.deadline_s
    f = casadi.Function(
        "f", [x], [mom.makespan_mean_s, mom.makespan_var_s2, deadline_probability(graph, mom, t_d)]
    )
    for _ in range(5):
        d = {
            station.operations[k].id: station.operations[k].d_min_s * rng.uniform(1.0, 1.3)
            for k in timed
        }
        num = station_moments(station, orders, d, THETA_FLOOR_S)
        mean_cs, var_cs, p_cs = (float(v) for v in f([d[station.operations[k].id] for k in timed]))
        # identical expressions in two libraries: rounding only
        assert mean_cs == pytest.approx(float(num.makespan_mean_s), rel=1e-12)
        assert var_cs == pytest.approx(float(num.makespan_var_s2), rel=1e-9)
        assert p_cs == pytest.approx(float(deadline_probability(graph, num, t_d)), abs=1e-12)


def test_product_tail_is_the_exact_probability_of_independent_sinks(rng):
    # Two robots without interaction: T = max(C1, C2) with C1, C2 independent normals, so
    # P(T <= t) = Phi1 * Phi2 exactly; the product form must equal Monte Carlo, while the
    # Clark form (a normal fitted to the max) is an approximation.
    ops = []
    for r in ("R1", "R2"):
        for k in range(5):
            ops.append(Operation(f"{r}m{k}", r, "move", 1.0, None, SIG))
            ops.append(Operation(f"{r}w{k}", r, "process", 0.0, None, None, (), WELD))
    station = Station("two", 20.0, 0.99, ("R1", "R2"), (), tuple(ops))
    t_d = 13.6
    p_product = float(
        deadline_probability(
            graph_of(station, {}), station_moments(station, {}, None, 0.0), t_d, "product"
        )
    )
    est = simulate_station(station, {}, None, 400_000, seed=9).probability_within(
        t_d, confidence=0.999
    )
    assert est.lower <= p_product <= est.upper


def test_infeasible_deadline_and_bad_gamma_are_named():
    station = chain_station()
    with pytest.raises(InfeasibleError, match="even by the fastest schedule"):
        build_normal_timing(station, {}, 0.99, 9.0)  # sum d_min + welds = 9.6 s > 9 s
    with pytest.raises(StationsError, match="gamma: 1.0"):
        build_normal_timing(station, {}, 1.0, 12.0)
    with pytest.raises(StationsError, match="tail: 'gumbel'"):
        build_normal_timing(station, {}, 0.99, 12.0, tail="gumbel")


def test_uniform_welds_are_accepted():
    ops = [
        Operation("m0", "R1", "move", 1.0, None, SIG),
        Operation("w0", "R1", "process", 0.0, None, None, (), UniformDuration(1.25, 1.55)),
    ]
    station = Station("u", 5.0, 0.99, ("R1",), (), tuple(ops))
    sol = solve_normal_timing(build_normal_timing(station, {}, 0.99, 3.0))
    # the single move takes all the slack the weld's 99 % level leaves (normal fit of U)
    u = UniformDuration(1.25, 1.55)
    expected = 3.0 - u.mean - stats.norm.ppf(0.99) * np.sqrt(u.variance + THETA_FLOOR_S**2)
    assert sol.durations_s["m0"] == pytest.approx(expected, abs=1e-6)
