"""The exact 2-D redundancy of ranged rows (robots/motion/half_planes.py), checked against a
brute-force vertex enumeration that shares no code with it."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from robots.motion.half_planes import facet_rows

#: a vertex of the brute force satisfies every half-plane to this, relative (its round-off
#: is ~1e-15; a larger one would admit crossings of lines that miss the polygon)
FEASIBLE = 1e-10


def half_planes(cx, cu, lower, upper, x_box):
    """(a, b, c) of a·x + b·u ≤ c: the finite sides of the rows and the box 0 ≤ x ≤ x_box."""
    planes = [(-1.0, 0.0, 0.0), (1.0, 0.0, x_box)]
    for p, q, lo, hi in zip(cx, cu, lower, upper, strict=True):
        if np.isfinite(hi):
            planes.append((p, q, hi))
        if np.isfinite(lo):
            planes.append((-p, -q, -lo))
    return np.array(planes, float)


def vertices(planes):
    """Every crossing of two of the lines that satisfies all half-planes (brute force)."""
    out = []
    for (a1, b1, c1), (a2, b2, c2) in itertools.combinations(planes, 2):
        det = a1 * b2 - a2 * b1
        if abs(det) < 1e-12 * (abs(a1 * b2) + abs(a2 * b1) + 1e-300):
            continue
        v = np.array([(c1 * b2 - c2 * b1) / det, (a1 * c2 - a2 * c1) / det])
        scale = np.abs(planes[:, 0] * v[0]) + np.abs(planes[:, 1] * v[1]) + np.abs(planes[:, 2])
        if np.all(planes[:, :2] @ v - planes[:, 2] <= FEASIBLE * scale):
            out.append(v)
    return np.array(out).reshape(-1, 2)


def support(v, directions):
    """max over the vertices of d·v, per direction: equal for equal polygons."""
    return np.max(v @ directions.T, axis=0)


def random_rows(rng, n, r):
    """Rows through a neighbourhood of the origin (so most polygons are not empty), some
    ranges one-sided, some rows repeated, a few with cu = 0 (a bound on x only)."""
    cx = rng.normal(size=(n, r))
    cu = rng.normal(size=(n, r))
    lower = -rng.uniform(0.05, 2.0, (n, r))
    upper = rng.uniform(0.05, 2.0, (n, r))
    lower[rng.random((n, r)) < 0.1] = -np.inf
    upper[rng.random((n, r)) < 0.1] = np.inf
    cu[rng.random((n, r)) < 0.03] = 0.0
    for arr in (cx, cu, lower, upper):  # row 1 a copy of row 0: one of them must stay
        arr[:, 1] = arr[:, 0]
    x_box = rng.uniform(0.0, 3.0, n)
    x_box[rng.random(n) < 0.1] = 0.0  # x fixed at 0: the polygon is a segment
    return cx, cu, lower, upper, x_box


def test_kept_rows_give_the_same_polygon_and_keep_every_facet(rng):
    n, r = 300, 12
    cx, cu, lower, upper, x_box = random_rows(rng, n, r)
    keep = facet_rows(cx, cu, lower, upper, x_box)
    angles = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
    directions = np.column_stack([np.cos(angles), np.sin(angles)])
    dropped = 0
    for i in range(n):
        rows = (cx[i], cu[i], lower[i], upper[i])
        full = half_planes(*rows, x_box[i])
        v_full = vertices(full)
        if len(v_full) == 0:  # an empty polygon: nothing is decided there
            assert keep[i].all()
            continue
        v_kept = vertices(half_planes(*(a[keep[i]] for a in rows), x_box[i]))
        size = np.max(np.abs(v_full)) + 1.0
        # the same polygon: its support in 64 directions, to the brute force's round-off
        np.testing.assert_allclose(
            support(v_kept, directions), support(v_full, directions), atol=1e-9 * size
        )
        # a facet (a side tight at two distinct vertices) is never dropped
        for k in range(r):
            for a, b, c in (
                (cx[i, k], cu[i, k], upper[i, k]),
                (-cx[i, k], -cu[i, k], -lower[i, k]),
            ):
                if not np.isfinite(c):
                    continue
                tight = np.abs(v_full @ np.array([a, b]) - c) <= 1e-9 * (abs(c) + size)
                if tight.sum() > 1 and np.ptp(v_full[tight], axis=0).max() > 1e-6 * size:
                    assert keep[i, k], (i, k)
        dropped += int((~keep[i]).sum())
    # the routine drops something: on these instances most rows are implied
    assert dropped > n * r // 3


def test_dense_grid_membership_is_unchanged(rng):
    """Points on a dense grid are inside all the rows exactly when inside the kept ones
    (away from the boundary by more than the margin, where a point's side is decided)."""
    n, r = 200, 10
    cx, cu, lower, upper, x_box = random_rows(rng, n, r)
    x_box = np.maximum(x_box, 0.1)
    keep = facet_rows(cx, cu, lower, upper, x_box)
    gx, gu = np.meshgrid(np.linspace(0.0, 1.0, 61), np.linspace(-4.0, 4.0, 161))
    for i in range(n):
        x, u = gx.ravel() * x_box[i], gu.ravel()
        value = cx[i][None] * x[:, None] + cu[i][None] * u[:, None]
        inside = (value >= lower[i]) & (value <= upper[i])
        margin = np.minimum(np.abs(value - lower[i]), np.abs(value - upper[i]))
        clear = margin.min(axis=1) > 1e-7
        assert np.array_equal(inside.all(axis=1)[clear], inside[:, keep[i]].all(axis=1)[clear])


def test_known_cases():
    """|u| ≤ 1 implies |u| ≤ 2 and |u + 0.1x| ≤ 3 on 0 ≤ x ≤ 1; a row that cuts the square
    off at a corner (x + u ≤ 1.5) is a facet; with no row bounding u, all are kept."""
    cx = np.array([[0.0, 0.0, 0.1, 1.0]])
    cu = np.array([[1.0, 1.0, 1.0, 1.0]])
    lower = np.array([[-1.0, -2.0, -3.0, -np.inf]])
    upper = np.array([[1.0, 2.0, 3.0, 1.5]])
    assert facet_rows(cx, cu, lower, upper, np.array([1.0])).tolist() == [
        [True, False, False, True]
    ]
    # x ≤ 0.4: the corner row x + u ≤ 1.5 no longer touches the square
    assert facet_rows(cx, cu, lower, upper, np.array([0.4])).tolist() == [
        [True, False, False, False]
    ]
    # u unbounded (no row with a finite range in u): undecided, every row kept
    only_x = facet_rows(
        np.array([[1.0, 1.0]]),
        np.array([[0.0, 0.0]]),
        np.array([[-1.0, -2.0]]),
        np.array([[1.0, 2.0]]),
        np.array([1.0]),
    )
    assert only_x.all()


@pytest.mark.parametrize("x_top", [0.0, 5.0])
def test_a_row_within_the_margin_of_a_vertex_is_kept(x_top):
    """u ≤ 1 + 1e-12 touches the square's top within the margin: kept (in doubt), while
    u ≤ 1.001 is clearly implied by u ≤ 1."""
    cx = np.zeros((1, 3))
    cu = np.ones((1, 3))
    lower = np.array([[-1.0, -np.inf, -np.inf]])
    upper = np.array([[1.0, 1.0 + 1e-12, 1.001]])
    assert facet_rows(cx, cu, lower, upper, np.array([x_top])).tolist() == [[True, True, False]]
