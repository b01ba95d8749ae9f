"""The execution simulator: event-driven cycles against the vectorised Monte Carlo, and the
station's rules (precedences, zone exclusion, duration bounds) in controlled cycles."""

from __future__ import annotations

import numpy as np
import pytest

from stations.errors import StationsError
from stations.model.graph import graph_of
from stations.model.montecarlo import simulate_station
from stations.online.controller import OnlineTimer, default_zone_orders
from stations.online.simulator import (
    TimerSettings,
    draw_deviations_s,
    fixed_plan_makespans_s,
    run_cycles,
    simulate_cycle,
)
from tests.stations.online.stations import two_robot_station


@pytest.fixture(scope="module")
def station():
    return two_robot_station()


def test_event_simulation_of_a_fixed_plan_equals_the_vectorised_one(station):
    # Two independent simulations of the same cycles: the event loop (heap of completions,
    # starts when the last predecessor completes) and the longest-path recursion of
    # stations.model.montecarlo. Same additions in a different order: equal to rounding.
    orders = default_zone_orders(station)
    timer = OnlineTimer(station, 0.9, zone_orders=orders)  # n_opt = 1: no re-solve
    graph = graph_of(station, orders)
    rows = draw_deviations_s(station, 200, seed=5)
    events = np.array([simulate_cycle(station, graph, r, timer).makespan_s for r in rows])
    plan = timer.initial_solution.durations_s
    np.testing.assert_allclose(
        events, fixed_plan_makespans_s(graph, plan, rows), rtol=0, atol=1e-12
    )
    # and the draws are montecarlo's own for the same seed
    plan_by_id = dict(zip(station.operation_ids, plan, strict=True))
    mc = simulate_station(station, orders, plan_by_id, 200, seed=5).makespan_s
    np.testing.assert_allclose(events, mc, rtol=0, atol=1e-12)


def test_controlled_cycles_keep_the_station_rules(station):
    orders = default_zone_orders(station)
    graph = graph_of(station, orders)
    timer = OnlineTimer(
        station, 0.9, zone_orders=orders, n_opt=8, trigger="both", solve_budget_s=None
    )
    ops = station.operations
    for row in draw_deviations_s(station, 20, seed=6):
        c = simulate_cycle(station, graph, row, timer)
        assert c.resolves > 0
        # S_v = max C_u over its predecessors (robot order, zone orders): exactly, no waiting
        for v, preds in enumerate(graph.predecessors):
            expected = max((c.completions_s[u] for u in preds), default=0.0)
            assert c.starts_s[v] == expected
        # no two blocks of the zone overlap (2.3)
        spans = [
            (
                c.starts_s[station.index(b.operation_ids[0])],
                c.completions_s[station.index(b.operation_ids[-1])],
            )
            for b in station.blocks_by_zone["Z"]
        ]
        spans.sort()
        for (_, end), (begin, _) in zip(spans[:-1], spans[1:], strict=True):
            assert begin >= end
        # every d_i the robots ran lies in [d̲_i, d̄_i]
        for k, op in enumerate(ops):
            assert op.d_min_s <= c.durations_s[k] <= op.upper_duration_s


def test_run_cycles_rejects_a_wrong_shape(station):
    settings = TimerSettings(0.9, default_zone_orders(station), station.deadline_s)
    with pytest.raises(StationsError, match="deviations_s has shape"):
        run_cycles(station, settings, np.zeros((3, 2)))
    with pytest.raises(StationsError, match="n_cycles"):
        draw_deviations_s(station, 0, seed=1)
