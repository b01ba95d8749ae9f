"""The maximum velocity curve of the grid law (robots/motion/jerk_law.py, _velocity_curve),
computed exactly from the rows' pairwise crossings, against a bisection on x that asks only
"is there a u that keeps every row at this x?" (what the curve was computed by before)."""

from __future__ import annotations

import numpy as np
import pytest

import robots.motion.jerk_law as jerk_law
from robots.motion.jerk_law import _velocity_curve
from tests.rapid_programs import zone
from tests.robots.motion.test_half_planes import random_rows
from tests.robots.motion.test_jerk_law import Q_B, movel, planned_laws

#: the bisection's steps: its answer is within 2^-STEPS of x_top of the exact curve
STEPS = 40


def bisection(cx, cu, lo, hi, x_top):
    """The largest x ∈ [0, x_top] with a u that keeps every row, by STEPS halvings (a row
    free of u, |cu| < 1e-12, bounds x itself); x_top where x_top itself is feasible."""
    free = np.abs(cu) < 1e-12
    safe = np.where(free, 1.0, cu)

    def feasible(x):
        cxx = cx * x[:, None]
        a, b = (lo - cxx) / safe, (hi - cxx) / safe
        u_lo = np.where(free, -np.inf, np.minimum(a, b)).max(axis=1)
        u_hi = np.where(free, np.inf, np.maximum(a, b)).min(axis=1)
        return (u_lo <= u_hi) & np.all(~free | ((lo <= cxx) & (cxx <= hi)), axis=1)

    top = np.minimum(x_top, 1e6)
    x_lo, x_hi = np.zeros_like(top), top.copy()
    for _ in range(STEPS):
        mid = 0.5 * (x_lo + x_hi)
        f = feasible(mid)
        x_lo, x_hi = np.where(f, mid, x_lo), np.where(f, x_hi, mid)
    return np.where(feasible(top), top, x_hi), feasible


def agree(rows, x_top):
    """The exact curve within the bisection's bracket (2^-STEPS·x_top, and 1e-13 relative
    for the round-off of the crossings, ~10 doubles of ~1e-16 each) of the bisection's."""
    exact = _velocity_curve(*rows, x_top)
    ref, _ = bisection(*rows, x_top)
    top = np.minimum(x_top, 1e6)
    np.testing.assert_array_less(np.abs(exact - ref), 2.0**-STEPS * top + 1e-13 * top + 1e-300)
    return exact, ref


def test_random_rows_give_the_bisections_curve(rng):
    # random rows through a neighbourhood of x = u = 0 (x = 0 feasible): one-sided ranges,
    # rows free of u (cu = 0), an exact copy of a row (parallel lines that never cross), and
    # a row scaled by 3 (the same line in other doubles); x_top up to 3 and 0 at some nodes
    cx, cu, lower, upper, x_top = random_rows(rng, 400, 12)
    for arr, f in ((cx, 3.0), (cu, 3.0), (lower, 3.0), (upper, 3.0)):
        arr[:, 2] = f * arr[:, 0]
    exact, ref = agree((cx, cu, lower, upper), x_top)
    at_top = exact == np.minimum(x_top, 1e6)
    # both kinds of node occur: the curve below x_top (a crossing binds) and at it
    assert 20 < np.sum(at_top) < 380
    assert np.array_equal(at_top, ref == x_top)


def test_curve_is_the_edge_of_the_feasible_x(rng):
    # independent of the bisection's path: just below the curve a u exists, just above it
    # (where it is below x_top) none does (1e-9 relative: far above the crossings' round-off,
    # far below the gaps between crossings of random rows)
    cx, cu, lower, upper, x_top = random_rows(rng, 400, 12)
    x_top = x_top * 50.0  # most nodes limited by a crossing
    exact = _velocity_curve(cx, cu, lower, upper, x_top)
    _, feasible = bisection(cx, cu, lower, upper, x_top)
    assert np.all(feasible(exact * (1.0 - 1e-9)))
    below = exact < x_top * (1.0 - 1e-9)
    assert np.sum(below) > 300
    assert not np.any(feasible(exact * (1.0 + 1e-9))[below])


def test_known_cases():
    # two nodes of rows |u + x| ≤ 1, |u − x| ≤ 1 (the curve is x = 1, at u = 0) and a third
    # row free of u, 2x ≤ 1 at node 1 (x ≤ 0.5); node 2: x = 0 infeasible (0.5 ≤ 0·u ≤ 1)
    inf = np.inf
    cx = np.array([[1.0, -1.0, 0.0], [1.0, -1.0, 2.0], [1.0, -1.0, 1.0]])
    cu = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
    lo = np.array([[-1.0, -1.0, -inf], [-1.0, -1.0, -inf], [-1.0, -1.0, 0.5]])
    hi = np.array([[1.0, 1.0, inf], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]])
    x = _velocity_curve(cx, cu, lo, hi, np.array([5.0, 5.0, 5.0]))
    assert x[0] == pytest.approx(1.0, rel=1e-15)  # one crossing, two doubles of round-off
    assert x[1] == 0.5
    assert x[2] == 0.0
    # x_top below the crossing: x_top itself
    assert _velocity_curve(cx[:1], cu[:1], lo[:1], hi[:1], np.array([0.25]))[0] == 0.25


def test_station_law_rows_give_the_bisections_curve(monkeypatch, robot, kin):
    # the rows of a planned law with torque rows (a z50 corner at 2 m/s: acceleration and
    # path torque rows, both binding somewhere): the exact curve is the bisection's
    rows = []
    real = jerk_law._velocity_curve

    def spy(*args):
        rows.append(args)
        return real(*args)

    monkeypatch.setattr(jerk_law, "_velocity_curve", spy)
    planned_laws(monkeypatch, robot, [movel(kin, Q_B, 2.0, zone(50)), movel(kin, Q_B * 0.5, 2.0)])
    assert rows
    for cx, cu, lo, hi, x_top in rows:
        assert cx.shape[1] == 12  # acceleration and torque rows
        exact, _ = agree((cx, cu, lo, hi), x_top)
        assert np.any(exact < x_top * (1.0 - 1e-6))  # the rows, not x_top, bind somewhere
