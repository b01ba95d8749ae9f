"""The dense check of a grid law's realisation (robots/motion/law_check.py)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import robots.motion.law_check as law_check
from robots.motion.law_check import CHECK_STEP_S, _check_times, law_stretch
from robots.motion.linear_path import LinearPath
from robots.motion.settings import TORQUE_CHECK_SHARE
from tests.rapid_programs import zone
from tests.robots.motion.test_jerk_law import Q_B, Q_C, dense_ratio, movel, planned_laws


@pytest.mark.parametrize("v_tcp", [0.5, 2.0])
def test_check_is_neither_lax_nor_strict(monkeypatch, robot, kin, v_tcp):
    # The law's own check (law_stretch) accepted the planned law: on an independent 20 kHz
    # grid with the nominal inverse dynamics it keeps every limit (0.5 % covers the path
    # torque coefficients' interpolation between IK knots, which the check uses). The same law
    # run 10 % faster is rejected by the check (stretch ≈ 1/0.9 × the accepted one's) and
    # really breaks a limit on the dense grid: the check is not too strict either (within 2 %).
    _, seen = planned_laws(monkeypatch, robot, [movel(kin, Q_B, v_tcp)])
    path, spline, derivs, lim, law = seen[-1]
    c = law_stretch(law, path, derivs, lim)
    assert c <= 1.0
    r = dense_ratio(robot, path, spline, derivs, lim, law)
    assert r <= 1.0 + 5e-3
    fast = law.stretched(0.9)
    c_fast = law_stretch(fast, path, derivs, lim)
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
    # block edge or on it, where a missing neighbour would change its slack), of 2048 (four
    # blocks here) and of the default size, the stretch is the float of one block over all
    # samples, exactly (every quantity is per sample; only the maxima combine). Each joint
    # limit in turn is made 1000x tighter (and the torque bound dropped), so that each is
    # the one that sets the stretch, through its own slack term.
    _, seen = planned_laws(monkeypatch, robot, [movel(kin, Q_B, 0.5)])
    path, spline, derivs, lim, law = seen[-1]
    default = law_check.CHECK_BLOCK
    assert len(_check_times(law.t_nodes)) > 4 * 2048  # several blocks of 2048
    for field in ("max_velocity_rad_s", "max_acceleration_rad_s2", "max_jerk_rad_s3"):
        tight = replace(lim, torque=None, **{field: getattr(lim, field) * 1e-3})
        stretch = {}
        for block in (3, 4, 2048, default, 10**9):
            monkeypatch.setattr(law_check, "CHECK_BLOCK", block)
            stretch[block] = law_stretch(law, path, derivs, tight)
        assert stretch[10**9] > 5.0  # set by the tightened limit (1000^(1/k), k = 1, 2, 3)
        assert stretch[3] == stretch[4] == stretch[2048] == stretch[10**9], field
        assert stretch[default] == stretch[10**9], field


def reference_stretch(prof, path, derivs, spline, lim) -> float:
    """law_stretch as it was before the one-pass derivatives: every sample in one block,
    q′ … q⁗ by SciPy's derivative splines, each quantity's ratio divided per sample."""
    t = _check_times(prof.t_nodes)
    sv, sd, sdd, sddd, sdddd = prof.evaluate(t, snap=True)
    gap = law_check._spacing(t)
    q1, q2, q3 = (d(sv) for d in derivs)
    q4 = spline.derivative(4)(sv)
    v, vv, vvv, v4 = (x[:, None] for x in (sd, sdd, sddd, sdddd))
    qd = q1 * v
    qdd = q1 * vv + q2 * v * v
    qddd = q1 * vvv + 3.0 * q2 * v * vv + q3 * v**3
    q4t = q1 * v4 + 4.0 * q2 * v * vvv + 3.0 * q2 * vv * vv + 6.0 * q3 * v * v * vv + q4 * v**4

    def slack(spacing, derivative):
        # the docstring's definition, written out: max |derivative| of a sample and its two
        # neighbours × 0.75 × its longer spacing (samples along the first axis here)
        d = np.abs(derivative)
        padded = np.concatenate([d[:1], d, d[-1:]])
        near = np.maximum(np.maximum(padded[:-2], padded[1:-1]), padded[2:])
        return near * (0.75 * spacing)[:, None]

    r_j = np.max((np.abs(qddd) + slack(gap, q4t)) / lim.max_jerk_rad_s3)
    r_a = np.max((np.abs(qdd) + slack(gap, qddd)) / lim.max_acceleration_rad_s2)
    r_v = np.max((np.abs(qd) + slack(gap, qdd)) / lim.max_velocity_rad_s)
    r_t = 0.0 if lim.torque is None else lim.torque.ratio(sv, sd, sdd) / TORQUE_CHECK_SHARE
    r_p = np.max((sd + slack(gap, sdd[:, None])[:, 0]) / path.speed_limit(sv))
    return max(r_v, math.sqrt(max(r_a, 0.0)), np.cbrt(r_j), math.sqrt(r_t), r_p) * (1 + 1e-6)


def test_check_equals_the_per_sample_check_whichever_limit_binds(monkeypatch, robot, kin):
    # The one-pass check against the check it replaced (reference_stretch), on a planned law
    # as planned and with each limit in turn made 1000x tighter, so that it sets the stretch
    # through its own terms: joint velocity, acceleration, jerk, the torque bound (its range
    # scaled) and the TCP/orientation limit (the path's v_tcp and v_ori scaled). Equal to
    # 1e-13 relative: the derivatives differ by round-off (1e-12 of their scale at most, see
    # test_path_derivatives.py), and the stretch is a maximum of them; a lost term or sample
    # would differ by its whole share.
    _, seen = planned_laws(
        monkeypatch, robot, [movel(kin, Q_B, 0.5, zone(50)), movel(kin, Q_C, 1.0, line=2)]
    )
    path, spline, derivs, lim, law = seen[-1]
    assert len(path.radii) == 1  # a corner: its speed limit and q‴ are in the check
    slow = LinearPath(path.points, path.rotations, path.radii, path.v_tcp * 1e-3, path.v_ori * 1e-3)
    torque = lim.torque
    tight_torque = replace(torque, lower=torque.lower * 1e-3, upper=torque.upper * 1e-3)
    cases = {
        "as planned": (path, lim),
        "velocity": (
            path,
            replace(lim, torque=None, max_velocity_rad_s=lim.max_velocity_rad_s * 1e-3),
        ),
        "acceleration": (
            path,
            replace(lim, torque=None, max_acceleration_rad_s2=lim.max_acceleration_rad_s2 * 1e-3),
        ),
        "jerk": (path, replace(lim, torque=None, max_jerk_rad_s3=lim.max_jerk_rad_s3 * 1e-3)),
        "torque": (path, replace(lim, torque=tight_torque)),
        "tcp": (slow, replace(lim, torque=None)),
    }
    for name, (p, limits) in cases.items():
        got = law_stretch(law, p, derivs, limits)
        expected = reference_stretch(law, p, derivs, spline, limits)
        assert got == pytest.approx(expected, rel=1e-13, abs=0.0), name
        # the tightened limit sets it: 1000^(1/k) of the planned law's share at least
        assert got <= 1.0 if name == "as planned" else got > 5.0, name
