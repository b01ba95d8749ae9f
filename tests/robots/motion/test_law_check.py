"""The dense check of a grid law's realisation (robots/motion/law_check.py)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import robots.motion.law_check as law_check
from robots.motion.law_check import CHECK_STEP_S, _check_times, law_stretch
from tests.robots.motion.test_jerk_law import Q_B, dense_ratio, movel, planned_laws


@pytest.mark.parametrize("v_tcp", [0.5, 2.0])
def test_check_is_neither_lax_nor_strict(monkeypatch, robot, kin, v_tcp):
    # The law's own check (law_stretch) accepted the planned law: on an independent 20 kHz
    # grid with the nominal inverse dynamics it keeps every limit (0.5 % covers the path
    # torque coefficients' interpolation between IK knots, which the check uses). The same law
    # run 10 % faster is rejected by the check (stretch ≈ 1/0.9 × the accepted one's) and
    # really breaks a limit on the dense grid: the check is not too strict either (within 2 %).
    _, seen = planned_laws(monkeypatch, robot, [movel(kin, Q_B, v_tcp)])
    path, spline, derivs, lim, law = seen[-1]
    c = law_stretch(law, path, derivs, spline, lim)
    assert c <= 1.0
    r = dense_ratio(robot, path, spline, derivs, lim, law)
    assert r <= 1.0 + 5e-3
    fast = law.stretched(0.9)
    c_fast = law_stretch(fast, path, derivs, spline, lim)
    assert c_fast == pytest.approx(c / 0.9, rel=5e-3)  # the dense slack terms shift it a bit
    assert dense_ratio(robot, path, spline, derivs, lim, fast) >= c_fast * 0.98


def test_check_samples_are_those_of_linspace_per_interval(rng):
    # The one-pass sample times against np.linspace on each node interval (what the check
    # used before): the same doubles, so the same check. Node spacings from 0.1 ms (fewer than
    # 4 check steps: the 4-step floor) to 10 ms (tens of steps).
    for scale in (1e-4, 1e-3, 1e-2):
        t_nodes = np.concatenate([[0.0], np.cumsum(rng.exponential(scale, size=120))])
        parts = [
            np.linspace(a, b, max(math.ceil((b - a) / CHECK_STEP_S), 4) + 1)[:-1]
            for a, b in zip(t_nodes[:-1], t_nodes[1:], strict=True)
        ]
        expected = np.concatenate([*parts, t_nodes[-1:]])
        assert np.array_equal(_check_times(t_nodes), expected)


def test_check_in_blocks_gives_the_numbers_of_one_block(monkeypatch, robot, kin):
    # law_stretch goes through its samples CHECK_BLOCK at a time, each block with its
    # neighbours for the slack: with blocks of 3 and 4 samples (every sample is next to a
    # block edge or on it, where a missing neighbour would change its slack) and of the
    # default size, the stretch is the float of one block over all samples, exactly (every
    # quantity is per sample; only the maxima combine). Each joint limit in turn is made
    # 1000x tighter (and the torque bound dropped), so that each is the one that sets the
    # stretch, through its own slack term.
    _, seen = planned_laws(monkeypatch, robot, [movel(kin, Q_B, 0.5)])
    path, spline, derivs, lim, law = seen[-1]
    default = law_check.CHECK_BLOCK
    assert len(_check_times(law.t_nodes)) > 2 * default  # several blocks of the default
    for field in ("max_velocity_rad_s", "max_acceleration_rad_s2", "max_jerk_rad_s3"):
        tight = replace(lim, torque=None, **{field: getattr(lim, field) * 1e-3})
        stretch = {}
        for block in (3, 4, default, 10**9):
            monkeypatch.setattr(law_check, "CHECK_BLOCK", block)
            stretch[block] = law_stretch(law, path, derivs, spline, tight)
        assert stretch[10**9] > 5.0  # set by the tightened limit (1000^(1/k), k = 1, 2, 3)
        assert stretch[3] == stretch[4] == stretch[default] == stretch[10**9], field
