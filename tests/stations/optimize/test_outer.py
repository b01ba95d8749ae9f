"""Outer approximation (method mean on large stations) against BONMIN and brute force."""

from __future__ import annotations

import math

import pytest

from stations.instances.random_station import synthetic_station
from stations.optimize import outer
from stations.optimize.cpsat import minimum_makespan_orders
from stations.optimize.energy_problem import fix_pairs_by_deadline
from stations.optimize.mean import OUTER_APPROXIMATION_PAIRS, solve_mean
from stations.optimize.outer import solve_mean_outer
from stations.optimize.timing import solve_timing
from tests.stations.problems import three_robot_station


@pytest.mark.parametrize(
    "station",
    [three_robot_station(), three_robot_station(9.0)]
    + [synthetic_station(seed, n_robots=4, n_operations=20, n_zones=4) for seed in (0, 1, 2)],
    ids=["three-11s", "three-9s", "synthetic-0", "synthetic-1", "synthetic-2"],
)
def test_outer_approximation_brackets_the_bonmin_optimum(station) -> None:
    exact = solve_mean(station, solver="bonmin")  # proven to a 1e-6 relative gap
    outer = solve_mean_outer(station, relative_gap=1e-4)
    assert exact.status == "optimal" and outer.status == "optimal"
    # Both bounds are valid for the same MINLP: each lies below the other's feasible energy
    # (BONMIN's bound is its objective less 1e-6 relative; the outer bound is HiGHS's dual).
    assert outer.bound <= exact.objective * (1 + 1e-9)
    assert exact.bound <= outer.objective * (1 + 1e-9)
    # ...and the outer result is within its stopping gap of BONMIN's optimum.
    assert outer.objective == pytest.approx(exact.objective, rel=1e-4 + 1e-6)
    assert outer.check().ok and outer.bound_source.startswith("outer approximation")


def test_auto_uses_outer_approximation_only_above_the_threshold() -> None:
    small = three_robot_station()
    assert len(fix_pairs_by_deadline(small, small.deadline_s)[1]) <= OUTER_APPROXIMATION_PAIRS
    assert solve_mean(small).details["solver"] == "bonmin"
    # 5 robots x 20 operations over 3 zones with 4 visits each: 32 open pairs.
    large = synthetic_station(0, n_robots=5, n_operations=20, n_zones=3, zone_visits_per_robot=4)
    assert len(fix_pairs_by_deadline(large, large.deadline_s)[1]) > OUTER_APPROXIMATION_PAIRS
    result = solve_mean(large, time_limit_s=300.0)
    assert result.details["solver"].startswith("outer-approximation")
    assert result.status == "optimal" and result.gap <= 1e-4 and result.check().ok


def test_a_loop_cut_before_its_first_master_returns_the_warm_start(monkeypatch) -> None:
    # The warm start (the minimum makespan's zone orders, timed by IPOPT) is a feasible schedule
    # before any MILP: if the master finds nothing in its time, the loop returns exactly that
    # schedule with status limit, never "no schedule".
    station = synthetic_station(0, n_robots=5, n_operations=20, n_zones=3, zone_visits_per_robot=4)
    monkeypatch.setattr(outer._Master, "solve", lambda self, *a: (-math.inf, None, False))
    result = solve_mean_outer(station)
    orders = minimum_makespan_orders(station)
    warm = solve_timing(station, orders, station.deadline_s)
    assert result.status == "limit" and result.check().ok
    assert result.zone_orders == warm.zone_orders
    assert result.objective == pytest.approx(
        warm.objective, rel=1e-12
    )  # the same NLP, solved twice
