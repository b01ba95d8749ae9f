"""Monte Carlo makespans against exact results: chains of normals, longest paths, Fig. 3.2."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from scipy import stats

from stations.chance.normal_moments import normal_moments
from stations.errors import StationsError
from stations.model.graph import PrecedenceGraph
from stations.model.montecarlo import simulate_makespan, wilson_interval


@dataclass(frozen=True)
class Normal:
    mean_s: float
    std_s: float

    def sample(self, rng, n):
        return rng.normal(self.mean_s, self.std_s, n)


@dataclass(frozen=True)
class Uniform:
    low_s: float
    high_s: float

    def sample(self, rng, n):
        return rng.uniform(self.low_s, self.high_s, n)


def test_wilson_interval_closed_forms():
    z = stats.norm.ppf(0.975)
    # k = 0: lower 0, upper z^2/(n+z^2); k = n mirrors it (algebra of the Wilson formula)
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(z**2 / (10 + z**2), rel=1e-12)
    lo, hi = wilson_interval(10, 10)
    assert hi == pytest.approx(1.0, abs=1e-15) and lo == pytest.approx(10 / (10 + z**2), rel=1e-12)
    # large n: close to the Wald interval p +- z sqrt(p(1-p)/n)
    lo, hi = wilson_interval(9_900, 10_000)
    wald = z * np.sqrt(0.99 * 0.01 / 10_000)
    assert (hi - lo) / 2 == pytest.approx(wald, rel=0.01)
    with pytest.raises(StationsError, match="successes=11"):
        wilson_interval(11, 10)


def test_chain_of_normals_matches_exact_cdf():
    # A chain 0 -> 1 -> ... -> 9: T = sum d_i + sum E_i is exactly normal.
    n = 10
    graph = PrecedenceGraph(tuple(() if i == 0 else (i - 1,) for i in range(n)))
    d = np.linspace(0.5, 2.0, n)
    parts = [Normal(0.1 * i, 0.05 + 0.02 * i) for i in range(n)]
    mean = d.sum() + sum(p.mean_s for p in parts)
    sd = np.sqrt(sum(p.std_s**2 for p in parts))
    samples = simulate_makespan(graph, d, parts, 200_000, seed=7)
    for z in (-2.0, 0.0, 1.5, 2.33):
        est = samples.probability_within(mean + z * sd, confidence=0.999)
        exact = stats.norm.cdf(z)
        # 99.9 % intervals so that the four checks together fail by chance < 0.4 % of seeds
        assert est.lower <= exact <= est.upper, (z, est, exact)
    est = samples.probability_within(mean + 2.33 * sd)  # one check at the 95 % level
    assert est.lower <= stats.norm.cdf(2.33) <= est.upper


def test_deterministic_makespan_is_the_longest_path():
    # diamond plus a side branch; longest path by enumerating every source-sink path
    edges = [(0, 1), (0, 2), (1, 3), (2, 3), (3, 5), (4, 5), (1, 6)]
    graph = PrecedenceGraph.from_edges(7, edges)
    d = np.array([1.0, 2.5, 1.0, 0.7, 4.0, 0.3, 2.1])
    succ = {i: [b for a, b in edges if a == i] for i in range(7)}

    def longest(i):
        return d[i] + max((longest(s) for s in succ[i]), default=0.0)

    expected = max(longest(i) for i in range(7) if not graph.predecessors[i])
    samples = simulate_makespan(graph, d, [None] * 7, 5, seed=1)
    np.testing.assert_allclose(samples.makespan_s, expected, rtol=0, atol=1e-12)


def test_same_seed_same_makespans_and_cycles_are_detected():
    graph = PrecedenceGraph(((), (0,), (0,), (1, 2)))
    parts = [Uniform(0, 1)] * 4
    a = simulate_makespan(graph, np.ones(4), parts, 1000, seed=3)
    b = simulate_makespan(graph, np.ones(4), parts, 1000, seed=3)
    np.testing.assert_array_equal(a.makespan_s, b.makespan_s)
    with pytest.raises(StationsError, match="cycle"):
        PrecedenceGraph(((2,), (0,), (1,)))


# Fig. 3.2: 1 -> {2, 3} -> 4. Shared: C4 = max(E1+E2, E1+E3) + E4; duplicated copies 1a, 1b.
FIG32_SHARED = PrecedenceGraph(((), (0,), (0,), (1, 2)))
FIG32_DUPLICATED = PrecedenceGraph(((), (), (0,), (1,), (2, 3)))


@pytest.mark.parametrize(
    "parts",
    [
        [Normal(1.0, 0.5), Normal(1.0, 0.2), Normal(1.1, 0.2), Normal(0.5, 0.1)],
        [Uniform(1.25, 1.55)] * 4,  # the thesis's weld distribution
    ],
)
def test_duplicated_copies_are_conservative(parts):
    n = 200_000
    shared = simulate_makespan(FIG32_SHARED, np.zeros(4), parts, n, seed=11)
    dup_parts = [parts[0], parts[0], parts[1], parts[2], parts[3]]
    dup = simulate_makespan(FIG32_DUPLICATED, np.zeros(5), dup_parts, n, seed=12)
    grid = np.quantile(dup.makespan_s, np.linspace(0.01, 0.99, 50))
    p_shared = np.array([np.mean(shared.makespan_s <= t) for t in grid])
    p_dup = np.array([np.mean(dup.makespan_s <= t) for t in grid])
    # P(C4 <= t) >= P(C4_hat <= t) up to sampling error: the SE of a difference of two
    # independent proportions is <= sqrt(2*0.25/n) = 1.6e-3; allow 4 SE.
    assert np.all(p_shared >= p_dup - 4 * np.sqrt(0.5 / n))
    # ... and the inequality is not an empty one: somewhere the gap is many SE wide.
    assert np.max(p_shared - p_dup) > 10 * np.sqrt(0.5 / n)


def test_normal_moments_follow_the_duplicated_model():
    # For the duplicated graph with normal E_i there is one max of two independent normals,
    # whose moments Clark gives exactly, plus an independent E4 whose moments add exactly:
    # normal_moments must match Monte Carlo of C4_hat up to sampling error. With n = 4e5,
    # SE(mean) = sd/632 and SE(sd) ~ sd/1260: 1 % and 0.5 % of sd are about 6 SE.
    parts = [Normal(1.0, 0.5), Normal(1.0, 0.2), Normal(1.1, 0.2), Normal(0.5, 0.1)]
    dup_parts = [parts[0], parts[0], parts[1], parts[2], parts[3]]
    dup = simulate_makespan(FIG32_DUPLICATED, np.zeros(5), dup_parts, 400_000, seed=5)
    mom = normal_moments(
        FIG32_DUPLICATED, [p.mean_s for p in dup_parts], [p.std_s**2 for p in dup_parts]
    )
    assert abs(mom.makespan_mean_s - dup.mean_s) < 0.01 * dup.std_s
    assert abs(np.sqrt(mom.makespan_var_s2) - dup.std_s) < 0.005 * dup.std_s
    # Same formulas on the shared graph give the same numbers: rho = 0 IS the duplication.
    mom_shared = normal_moments(
        FIG32_SHARED, [p.mean_s for p in parts], [p.std_s**2 for p in parts]
    )
    assert mom_shared.makespan_mean_s == pytest.approx(mom.makespan_mean_s, rel=1e-14)
    assert mom_shared.makespan_var_s2 == pytest.approx(mom.makespan_var_s2, rel=1e-14)


def test_chain_moments_are_exact():
    graph = PrecedenceGraph(((), (0,), (1,)))
    mom = normal_moments(graph, [1.0, 2.0, 3.0], [0.1, 0.2, 0.3])
    # a single sink and no merges: plain sums
    assert mom.makespan_mean_s == pytest.approx(6.0, abs=1e-14)
    assert mom.makespan_var_s2 == pytest.approx(0.6, abs=1e-14)


def test_agrees_with_the_matrix_walk_draw_for_draw():
    # An independent walk of the same station: an (n_samples, n) matrix of D_i = d_i + E_i,
    # drawn in station order from one generator, through stations.model.graph.earliest_starts on
    # the arcs of robot order, precedences and zone orders (no PrecedenceGraph, no forced
    # block arcs). The same seed must give the same makespans up to float summation order
    # (1e-9 s). stations.model.schedule.sample_makespans is the simulator with a generator: equal.
    from stations.formats.station_file import load_station
    from stations.model.graph import earliest_starts, predecessor_lists, topological_order
    from stations.model.montecarlo import simulate_station
    from stations.model.schedule import sample_makespans
    from stations.optimize.cpsat import minimum_makespan_orders
    from tests.stations.problems import SYNTHETIC_B_PATHS

    station = load_station(SYNTHETIC_B_PATHS[0])
    orders = minimum_makespan_orders(station)
    durations = {op.id: op.d_min_s * 1.1 for op in station.operations if op.is_timed}
    ours = simulate_station(station, orders, durations, 2000, seed=4).makespan_s
    rng = np.random.default_rng(4)
    n = len(station.operations)
    draws = np.tile(station.deterministic_durations_s(durations), (2000, 1))
    for k, op in enumerate(station.operations):
        if op.stochastic is not None:
            draws[:, k] += op.stochastic.sample(rng, 2000)
    arcs = station.arcs(orders)
    starts = earliest_starts(topological_order(n, arcs), predecessor_lists(n, arcs), draws)
    theirs = np.max(starts + draws, axis=1)
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-9)
    sampled = sample_makespans(station, durations, orders, np.random.default_rng(4), 2000)
    np.testing.assert_array_equal(sampled, ours)  # one code path, one generator state
