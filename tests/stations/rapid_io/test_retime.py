"""Robot code out: the refinement meets d_i within 2 % from below, or names the operation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from robots.rapid import parse_file
from sigfit.operation import operations
from stations.rapid_io.retime import (
    DURATION_TOLERANCE,
    MAX_REFINE_PLANS,
    RetimeError,
    refine_setting,
    retime_operation,
)
from tests.stations.rapid_examples import TWO_ROBOTS as DATA

# A model of a planned duration in v_tcp [m/s]: a 1.2 m cruise at v, 0.4 s of ramps, sampled
# at 1 kHz (the planner's steps of one sample), and a step of ``jump_s`` below ``v_jump``
# (a blend whose arrival speed changes rung, the kind of step MOTION.md describes).
L_M, RAMP_S, SAMPLE_S = 1.2, 0.4, 1e-3


def planned_duration_s(v: float, jump_s: float = 0.0, v_jump: float = 0.6) -> float:
    d = L_M / v + RAMP_S + (jump_s if v < v_jump else 0.0)
    return math.ceil(d / SAMPLE_S) * SAMPLE_S


class _Signature:
    """A stand-in v_tcp signature whose inversion is off by ``bias`` (the refinement must
    correct it)."""

    def __init__(self, d_min_s: float, bias: float = 1.3) -> None:
        self.d_min_s = d_min_s
        self.bias = bias

    def setting_for_duration(self, d, parameters=None):
        return "v_tcp", self.bias * L_M / max(d - RAMP_S, 1e-3)


@pytest.fixture(scope="module")
def op():
    # MoveL a4 (fly-by), ReleaseZone Z1, MoveL a5 (fine): programmed v2500.
    return operations(parse_file(DATA / "ra.mod"))[1]


def test_refinement_meets_every_target_from_below_on_a_dense_grid():
    # Durations from d(2.5 m/s) to d(0.05 m/s), with 1 ms steps and no larger one: every
    # target is reachable, so every one must be met within the refinement's 0.5 % from below.
    d_fast = planned_duration_s(2.5)
    for target in np.geomspace(d_fast * 1.001, planned_duration_s(0.05), 200):
        r = refine_setting(planned_duration_s, 1.0, float(target), 0.05, 2.5)
        assert r.planned_duration_s <= target  # never longer than d_i: the deadline holds
        # 0.5 % (REFINE_TOLERANCE) below, or a 1 ms sample below for the shortest targets.
        assert r.planned_duration_s >= min(target * 0.995, target - SAMPLE_S), target
        assert r.planned_duration_s == pytest.approx(planned_duration_s(r.value), abs=0.0)
        assert r.n_plans <= MAX_REFINE_PLANS


def test_a_step_is_crossed_by_the_bracket():
    # A 40 ms step at 0.6 m/s (d jumps 2.400 → 2.440 s): a target just above the step is met
    # (the bracket holds across the step), a target inside it gives the step's faster side.
    jump = 0.04

    def plan(v):
        return planned_duration_s(v, jump)

    d_above = planned_duration_s(0.59, jump)
    r = refine_setting(plan, 2.0, d_above + 0.005, 0.05, 2.5)
    assert d_above + 0.005 - 0.005 * (d_above + 0.005) <= r.planned_duration_s <= d_above + 0.005
    r = refine_setting(plan, 2.0, 2.43, 0.05, 2.5)
    assert r.planned_duration_s == pytest.approx(2.4, abs=SAMPLE_S)  # the faster side of it
    (v_fast, d_fast), (v_slow, d_slow) = r.bracket
    assert d_fast <= 2.43 < d_slow and v_slow < 0.6 <= v_fast


def test_target_within_2_percent_is_written(op):
    sig = _Signature(planned_duration_s(2.5))
    for stretch in (1.1, 1.5, 2.5):
        target = stretch * sig.d_min_s
        r = retime_operation("A", op, sig, target, lambda o, p, v: planned_duration_s(v))
        assert r.parameter == "v_tcp"
        assert target * (1 - DURATION_TOLERANCE) <= r.planned_duration_s <= target
        # The programmed value is the sweep's reference; the written one is slower.
        assert r.value < r.reference_value == pytest.approx(2.5)


def test_target_inside_a_step_is_an_error_naming_the_operation(op):
    # A 10 % step (2.400 → 2.640 s at 0.6 m/s): 2.60 s is 7.7 % above the step's faster side
    # and below its slower side, so no speed reaches it within 2 %.
    sig = _Signature(planned_duration_s(2.5))

    def plan(o, p, v):
        return planned_duration_s(v, 0.24)

    with pytest.raises(RetimeError) as e:
        retime_operation("A", op, sig, 2.60, plan)
    msg = str(e.value)
    assert "\n" not in msg
    for part in ("A ", op.operation_id, f"ra.mod:{op.first_line}", "2.6000 s", "best 2.4000 s"):
        assert part in msg, (part, msg)
    assert "steps from 2.4000 s" in msg


def test_target_shorter_than_the_fastest_is_an_error(op):
    sig = _Signature(planned_duration_s(2.5))
    with pytest.raises(RetimeError, match=rf"{op.operation_id}.*shorter than the operation's"):
        retime_operation("A", op, sig, 0.9 * sig.d_min_s, lambda o, p, v: planned_duration_s(v))


def test_target_slower_than_the_slowest_setting_is_an_error(op):
    # lowest_value(v_tcp) is the sweep's floor; a target far beyond d(floor) cannot be met.
    sig = _Signature(planned_duration_s(2.5))
    slowest = planned_duration_s(op.lowest_value("v_tcp"))
    with pytest.raises(RetimeError, match="even the slowest v_tcp"):
        retime_operation("A", op, sig, 1.5 * slowest, lambda o, p, v: planned_duration_s(v))


def test_the_slowest_setting_is_asked_for_as_itself():
    # AccSet's range [20, 100] %: a target beyond the slowest setting's duration drives the
    # search to lo, which it reaches through exp(log 20) = 19.999999999999996. The plan
    # refuses anything outside the range, as MotionSettings does (Station A's demo stopped
    # on R4.op01 there); the answer is the slowest setting, exactly 20.
    asked = []

    def plan(acc):
        asked.append(acc)
        if not 20.0 <= acc <= 100.0:
            raise ValueError(f"acc {acc!r} outside [20, 100]")
        return 2.0 * (100.0 / acc) ** 0.5

    r = refine_setting(plan, 30.0, 10.0, 20.0, 100.0)
    assert min(asked) >= 20.0
    assert r.value == 20.0
    assert r.planned_duration_s == pytest.approx(plan(20.0), abs=0.0)


@pytest.mark.parametrize("bias", [1.0, 0.8, 1.3])
def test_few_plans_from_a_fair_inversion(bias):
    # The refinement aims at the middle of its window with Newton steps in log-log, then the
    # bracket's secant: on the model (d ∝ 1/v plus ramps, 1 ms steps) it needs 2 plans when
    # the inversion is exact and 4 at most when it is 20–30 % off, over 200 targets (the
    # earlier false position kept 10 % of the bracket away from its ends and crept: 10.5 plans
    # on average from an exact inversion). The bound 5 leaves one plan of room.
    d_fast = planned_duration_s(2.5)
    n_plans = []
    for target in np.geomspace(d_fast * 1.001, planned_duration_s(0.05), 200):
        v0 = bias * L_M / max(target - RAMP_S, 1e-3)
        r = refine_setting(planned_duration_s, v0, float(target), 0.05, 2.5)
        assert min(target * 0.995, target - SAMPLE_S) <= r.planned_duration_s <= target
        n_plans.append(r.n_plans)
    assert max(n_plans) <= 5


@given(
    scale=st.floats(0.2, 5.0),
    power=st.floats(0.3, 2.5),
    base=st.floats(0.0, 1.0),
    jump=st.floats(0.0, 0.3),
    v_jump=st.floats(0.06, 2.4),
    bias=st.floats(0.3, 3.0),
    where=st.floats(0.0, 1.0),
)
def test_any_falling_duration_is_met_from_below_or_named_a_step(
    scale, power, base, jump, v_jump, bias, where
):
    # d(v) = scale/v^power + base, sampled at 1 ms, with a step of ``jump`` below v_jump: any
    # target between d(hi) and d(lo) is met within the window from below, or the result is
    # the faster side of a step the bracket holds (nothing between its ends), never above
    # the target, within MAX_REFINE_PLANS.
    lo, hi = 0.05, 2.5

    def plan(v):
        d = scale / v**power + base + (jump if v < v_jump else 0.0)
        return math.ceil(d / SAMPLE_S) * SAMPLE_S

    d_hi, d_lo = plan(hi), plan(lo)
    target = d_hi + where * (d_lo - d_hi)
    v0 = min(max(bias * (scale / max(target - base, 1e-3)) ** (1.0 / power), lo), hi)
    r = refine_setting(plan, v0, target, lo, hi)
    assert r.n_plans <= MAX_REFINE_PLANS + 1
    assert r.planned_duration_s == plan(r.value)
    if d_hi > target:
        assert r.value == hi
        return
    assert r.planned_duration_s <= target
    if r.planned_duration_s < min(target * 0.995, target - SAMPLE_S):
        # only across a step of the planned duration (the 1 ms samples or the jump): the
        # bracket holds the target, and has shrunk onto the step or used up its plans
        assert r.bracket is not None
        (v_fast, d_fast), (v_slow, d_slow) = r.bracket
        assert d_fast <= target < d_slow
        assert math.log(v_fast / v_slow) < 1e-6 or r.n_plans >= MAX_REFINE_PLANS
