"""Closed forms of jerk-limited speed changes (robots.motion.scurve)."""

from __future__ import annotations

import math

import numpy as np

from robots.motion.scurve import _bisected_speed, _speed_change_distance, reachable_speed


def test_reachable_speed_is_the_edge_of_the_distance_bound(rng):
    """On seeded random speed changes (both regimes: the acceleration reaching a or not), the
    closed-form speed is the largest double v <= v_cap whose speed change fits in d: D(v) <= d
    and D(next double) > d, and it is the double the bisection converges to. Exact: both
    are statements about neighbouring doubles."""
    regimes = set()
    for _ in range(3000):
        v0 = float(rng.choice([0.0, rng.uniform(0.0, 2.0)]))
        v_cap = v0 + float(rng.uniform(1e-3, 3.0))
        a, j = float(rng.uniform(0.1, 20.0)), float(rng.uniform(1.0, 300.0))
        d = float(rng.uniform(0.0, 0.5))
        v = reachable_speed(v0, d, v_cap, a, j)
        assert v0 <= v <= v_cap
        assert _speed_change_distance(v0, v, a, j) <= d
        if v < v_cap:
            assert _speed_change_distance(v0, math.nextafter(v, math.inf), a, j) > d
            assert v == _bisected_speed(v0, d, v_cap, a, j)
            regimes.add(v - v0 <= a * a / j)
    assert regimes == {True, False}, "both closed forms exercised"


def test_reachable_speed_keeps_a_jerk_limited_profile_inside_the_distance():
    """Independent: integrate the S-curve (jerk j up to a, hold, jerk -j) from v0 to the
    reachable speed at 1 µs; it ends at that speed and covers d (v_cap = 10 m/s is out of
    reach, so the bound is tight). Tolerances: the phases are rounded to whole microseconds
    and integrated by rectangles, errors of order 1e-5 relative; 1e-4 / 1e-3 leave room."""
    v0, d, a, j = 0.2, 0.3, 4.0, 40.0
    v1 = reachable_speed(v0, d, 10.0, a, j)
    dv = v1 - v0
    a_peak = min(a, math.sqrt(dv * j))
    t_j = a_peak / j
    t_a = dv / a_peak - t_j
    dt = 1e-6
    jerk = np.concatenate(
        [np.full(round(t_j / dt), j), np.zeros(round(t_a / dt)), np.full(round(t_j / dt), -j)]
    )
    acc = np.cumsum(jerk) * dt
    vel = v0 + np.cumsum(acc) * dt
    dist = float(np.sum(vel) * dt)
    assert abs(vel[-1] - v1) < 1e-4 * v1  # the profile ends at the reachable speed
    assert abs(dist - d) < 1e-3 * d, (dist, d)
