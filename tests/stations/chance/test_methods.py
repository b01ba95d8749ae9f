"""The stochastic methods on B1–B3: Monte Carlo meets γ, energy falls with t_d, complete wins."""

from __future__ import annotations

import itertools

import pytest

from stations.apps.paper_b import initial_deadline_s
from stations.chance.methods import (
    solve_complete,
    solve_makespan_normal,
    solve_mean_normal,
    solve_normal,
)
from stations.errors import InfeasibleError
from stations.formats.station_file import load_station
from stations.model.graph import all_zone_orders
from tests.stations.problems import SYNTHETIC_B_PATHS

GAMMA = 0.99
MC = 100_000  # Wilson half-width ~0.0006 at p = 0.99


@pytest.fixture(scope="module")
def paper_b():
    """B1–B3 with t_d,0 recomputed (20 000 cycles: enough for a deadline, fast)."""
    out = []
    for path in SYNTHETIC_B_PATHS:
        station = load_station(path)
        out.append((station, initial_deadline_s(station, n_samples=20_000, seed=5)))
    return out


@pytest.fixture(scope="module")
def optima(paper_b):
    """Every stochastic method on every station at t_d,0 and t_d,0 + 2 s."""
    results = []
    for station, t_d0 in paper_b:
        for offset in (0.0, 2.0):
            t_d = t_d0 + offset
            seeds = []
            for f in (solve_mean_normal, solve_makespan_normal):
                try:
                    seeds.append(f(station, gamma=GAMMA, deadline_s=t_d, mc_samples=MC, mc_seed=1))
                except InfeasibleError:
                    pass  # mean+normal on B3 at t_d,0: the mean method's orders cannot make it
            results += seeds
            start = min(seeds, key=lambda r: r.objective)
            results.append(
                solve_complete(
                    station, gamma=GAMMA, deadline_s=t_d, mc_samples=MC, mc_seed=1, start=start
                )
            )
    return results


def test_every_optimum_meets_gamma_in_simulation(optima):
    # The Wilson 95 % lower limit of the simulated probability at least gamma - 0.005: the
    # normal approximation is not exact (uniform welds, Clark's recursion at interior
    # merges), and 0.005 is what it may lose on B1-B3.
    assert len(optima) >= 16
    for r in optima:
        assert r.status == "optimal", r.message
        assert r.details["mc_interval"][0] >= GAMMA - 0.005, (r.station.name, r.method, r.message)
        assert r.max_constraint_violation() == 0.0  # the expected schedule meets the deadline


def test_complete_is_never_worse_than_mean_normal(optima):
    by_key = {(r.station.name, r.deadline_s, r.method): r for r in optima}
    compared = 0
    for (name, t_d, method), r in by_key.items():
        if method == "complete" and (name, t_d, "mean+normal") in by_key:
            # 1e-9 relative: same IPOPT problem when the orders coincide
            assert r.objective <= by_key[(name, t_d, "mean+normal")].objective * (1 + 1e-9)
            compared += 1
    assert compared >= 5


def test_complete_finds_the_best_order_by_brute_force(paper_b):
    # Independent of solve_complete's search: enumerate with itertools, time each acyclic
    # order with the normal method, take the least energy.
    station, t_d0 = paper_b[2]  # B3, where mean+normal is infeasible at t_d,0
    t_d = t_d0 + 0.5
    zones = [z for z in station.zones if len(station.blocks_by_zone[z]) > 1]
    best = float("inf")
    for combo in itertools.product(
        *[itertools.permutations(b.key for b in station.blocks_by_zone[z]) for z in zones]
    ):
        orders = dict(zip(zones, combo, strict=True))
        if orders not in list(all_zone_orders(station)):
            continue
        try:
            r = solve_normal(station, orders, gamma=GAMMA, deadline_s=t_d, mc_samples=0)
        except InfeasibleError:
            continue
        best = min(best, r.objective)
    complete = solve_complete(station, gamma=GAMMA, deadline_s=t_d, mc_samples=0)
    # IPOPT local optima from different starts: agree to 1e-6 relative
    assert complete.objective == pytest.approx(best, rel=1e-6)


def test_energy_falls_as_the_deadline_grows(paper_b):
    station, t_d0 = paper_b[1]
    energies = []
    for offset in (0.0, 0.5, 1.0, 2.0, 4.0):
        r = solve_makespan_normal(station, gamma=GAMMA, deadline_s=t_d0 + offset, mc_samples=0)
        energies.append(r.objective)
    # a larger deadline only enlarges the feasible set; 1e-6 relative for IPOPT's tolerance
    for a, b in zip(energies, energies[1:], strict=False):
        assert b <= a * (1 + 1e-6)
    assert energies[-1] < 0.95 * energies[0]  # and it does fall, by more than 5 % here
