"""OnlineTimer: the plan at t = 0, zero variance, cut-off re-solves, deadline misses."""

from __future__ import annotations

import numpy as np
import pytest

from stations.chance.normal import build_normal_timing, solve_normal_timing
from stations.errors import StationsError
from stations.model.graph import graph_of
from stations.model.montecarlo import wilson_interval
from stations.online.controller import OnlineTimer, default_zone_orders
from stations.online.simulator import (
    TimerSettings,
    draw_deviations_s,
    run_cycles,
    simulate_cycle,
)
from stations.optimize.timing import solve_timing
from tests.stations.online.stations import deterministic, two_robot_station

GAMMA = 0.9


@pytest.fixture(scope="module")
def station():
    return two_robot_station(gamma=GAMMA)


def test_first_plan_is_paper_b_normal_optimum(station):
    # The remaining problem at t = 0 (its own graph with the node "now", a parametric SX
    # function) against Paper B's normal method (Opti, MX) on the same orders. The node "now"
    # only adds Clark maxima with the deterministic input 0 s, 8 s below every other input
    # (exact to rounding); IPOPT's tolerance 1e-7 on an objective of order 1 leaves the
    # energies within 1e-6 relative and the durations within 1 ms (a flat optimum in d).
    orders = default_zone_orders(station)
    timer = OnlineTimer(station, GAMMA, zone_orders=orders)
    ref = solve_normal_timing(build_normal_timing(station, orders, GAMMA, tail="product"))
    assert ref.success
    assert timer.initial_solution.energy_j == pytest.approx(ref.energy_j, rel=1e-6)
    for k, op in enumerate(station.operations):
        assert timer.initial_solution.durations_s[k] == pytest.approx(
            ref.durations_s[op.id], abs=1e-3
        )


def test_zero_variance_reproduces_the_offline_optimum(station):
    # With every Var[E_i] = 0 nothing is learnt during the cycle: each re-solve must return
    # the plan of t = 0 (Bellman's principle on a deterministic problem), and that plan is the
    # deterministic timing optimum (solve_timing, a different formulation with starts as
    # variables). The chance constraint still floors σ at 1 ms, which moves the deadline in
    # by z·1 ms (z = Φ⁻¹(0.9^½) = 1.6) plus ≤ 0.4 ms per Clark max near a tie: well below
    # 10 ms, so the energy lies between the timing optima at t_d and t_d − 10 ms.
    det = deterministic(station)
    orders = default_zone_orders(det)
    timer = OnlineTimer(
        det, GAMMA, zone_orders=orders, n_opt=4, trigger="both", solve_budget_s=None
    )
    cycle = simulate_cycle(det, graph_of(det, orders), np.zeros(len(det.operations)), timer)
    assert cycle.resolves >= 4 + 1  # 3 interval instants, completions; all succeeded
    assert cycle.failed_resolves == 0
    e_at_td = solve_timing(det, orders).energy_j
    e_tighter = solve_timing(det, orders, det.deadline_s - 0.010).energy_j
    assert e_at_td <= cycle.energy_j * (1 + 1e-7) and cycle.energy_j <= e_tighter
    assert cycle.makespan_s <= det.deadline_s
    # Every re-solve kept the t = 0 plan, up to the 1 ms floor on Clark's θ: a re-solve at a
    # completion sees max(C_pred = t_k, now = t_k), a tie of deterministic inputs whose
    # smoothed max is late by θ·φ(0) = 0.4 ms, so a later plan may be shorter by that per
    # tie on the path (0.6 ms measured); 1 ms.
    np.testing.assert_allclose(cycle.durations_s, timer.initial_solution.durations_s, atol=1e-3)


def test_cut_off_resolve_keeps_the_previous_plan(station):
    # A budget of 1 ns stops IPOPT before its first iteration: every re-solve fails, the plan
    # in force stays the t = 0 plan, and with zero variance that plan meets the deadline.
    det = deterministic(station)
    orders = default_zone_orders(det)
    timer = OnlineTimer(
        det, GAMMA, zone_orders=orders, n_opt=8, trigger="both", solve_budget_s=1e-9
    )
    cycle = simulate_cycle(det, graph_of(det, orders), np.zeros(len(det.operations)), timer)
    failed = [r for r in timer.records if r.status != "nothing_to_time"]
    assert failed and all(not r.success for r in failed)
    assert {r.status for r in failed} == {"Maximum_WallTime_Exceeded"}
    np.testing.assert_array_equal(cycle.durations_s, timer.initial_solution.durations_s)
    assert cycle.makespan_s <= det.deadline_s
    # the same on stochastic cycles: the robots run exactly the offline plan
    rows = draw_deviations_s(station, 5, seed=3)
    timer_s = OnlineTimer(station, GAMMA, zone_orders=orders, n_opt=8, solve_budget_s=1e-9)
    for row in rows:
        c = simulate_cycle(station, graph_of(station, orders), row, timer_s)
        np.testing.assert_array_equal(c.durations_s, timer_s.initial_solution.durations_s)


def _miss_rate_ok(makespans: np.ndarray, deadline_s: float, gamma: float) -> tuple[bool, str]:
    """P(T ≤ t_d) ≥ γ is not rejected: the Wilson 99.9 % upper limit of the met share ≥ γ.

    A controller that spends more slack than γ allows (P = 0.87 for γ = 0.9 over 10⁴ cycles:
    10 standard errors) fails; one that honours γ fails once in 2000 runs.
    """
    met = int(np.count_nonzero(makespans <= deadline_s))
    lo, hi = wilson_interval(met, makespans.size, 0.999)
    return hi >= gamma, f"P = {met / makespans.size:.4f}, Wilson 99.9 % [{lo:.4f}, {hi:.4f}]"


@pytest.mark.parametrize(
    ("n_opt", "trigger", "cycles"), [(1, "interval", 10_000), (2, "interval", 400)]
)
def test_deadline_misses_within_gamma_quick(station, n_opt, trigger, cycles):
    # Quick version of the slow test below: the offline plan over 10⁴ vectorised cycles, and
    # one online setting over 400 cycles (one re-solve each).
    settings = TimerSettings(
        GAMMA, default_zone_orders(station), station.deadline_s, n_opt, trigger, None
    )
    batch = run_cycles(station, settings, draw_deviations_s(station, cycles, seed=11))
    ok, text = _miss_rate_ok(batch.makespan_s, station.deadline_s, GAMMA)
    assert ok, text


@pytest.mark.slow
@pytest.mark.parametrize(
    ("n_opt", "trigger"),
    [
        (1, "interval"),
        (2, "interval"),
        (4, "interval"),
        (8, "interval"),
        (16, "interval"),
        (1, "completion"),
    ],
)
def test_deadline_misses_within_gamma(station, n_opt, trigger):
    settings = TimerSettings(
        GAMMA, default_zone_orders(station), station.deadline_s, n_opt, trigger, None
    )
    batch = run_cycles(station, settings, draw_deviations_s(station, 10_000, seed=12), workers=2)
    ok, text = _miss_rate_ok(batch.makespan_s, station.deadline_s, GAMMA)
    assert ok, text


def test_api_errors_name_the_operation(station):
    timer = OnlineTimer(station, GAMMA)
    timer.started("R1_m0", 0.0)
    with pytest.raises(StationsError, match="R1_m0.*already started"):
        timer.started("R1_m0", 0.1)
    with pytest.raises(StationsError, match="R2_m0.*never started"):
        timer.finished("R2_m0", 1.0)
    with pytest.raises(StationsError, match="nope"):
        timer.duration("nope")
    with pytest.raises(StationsError, match="n_opt"):
        OnlineTimer(station, GAMMA, n_opt=0)
    with pytest.raises(StationsError, match="trigger"):
        OnlineTimer(station, GAMMA, trigger="sometimes")


def test_planned_duration_and_speed_scale(station):
    timer = OnlineTimer(station, GAMMA, speed_for_duration=lambda op_id, d: ("v_tcp", d))
    planned = timer.started("R1_m0", 0.0)
    d = timer.initial_solution.durations_s[station.index("R1_m0")]
    assert planned.duration_s == d
    assert planned.speed_scale == pytest.approx(1.0 / d)  # d_min = 1 s
    assert planned.setting == ("v_tcp", d)
