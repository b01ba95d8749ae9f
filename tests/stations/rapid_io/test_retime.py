"""Robot code out: the refinement meets d_i within 2 % from below, or names the operation."""

from __future__ import annotations

import math

import numpy as np
import pytest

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
