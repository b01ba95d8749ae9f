"""Which ranged rows of a two-variable system are facets of its polygon (exact 2-D redundancy).

At each of N points (a grid law's nodes) R ranged rows bound the same two variables,

    lower_k ≤ cx_k·x + cu_k·u ≤ upper_k,   k = 1 … R,   with   0 ≤ x ≤ x_box,

and their 2R half-planes cut a convex polygon P out of the (x, u) plane. A half-plane that
holds with room to spare at every vertex of P contains P, and so do all of them at once:
P is the intersection of the tangent cones at its vertices, and each cone is made of the
half-planes tight at its vertex. So P is the polygon of the box and the half-planes tight
at some vertex; a row both of whose half-planes are slack everywhere on P is implied by the
others and may go, and the feasible set of any problem that holds these rows is unchanged.

P is found by cutting planes, all N polygons at once: start from a box that contains it and
clip (Sutherland–Hodgman) by the half-plane that the polygon violates most, until none is
violated; P's facets are a few of the 2R half-planes, so a few clips do.
"""

from __future__ import annotations

import numpy as np

#: A half-plane is slack at P if it holds with this margin at every vertex, relative to
#: the size of its terms on P (|a|·max|x| + |b|·max|u| + |c|) [1] (choice: far above the
#: round-off of the clipping, ~1e-15 relative; a half-plane closer than this is kept).
RELATIVE_MARGIN = 1e-9
#: A polygon violates a half-plane if a vertex is outside it by more than this, relative as
#: above [1] (choice: above the round-off of a clip, so that the half-plane just clipped by
#: is never chosen again; one violated by less is kept by RELATIVE_MARGIN anyway).
VIOLATION = 1e-12


def facet_rows(cx, cu, lower, upper, x_box) -> np.ndarray:
    """Which rows bound the polygon of their point (True: keep; False: implied by the others).

    Args:
        cx, cu: the rows' coefficients of x and u. Shape (n_points, n_rows).
        lower, upper: the rows' ranges (±inf: that side is absent). Shape (n_points, n_rows).
        x_box: the largest x at each point (x ≥ 0 always) [units of x]. Shape (n_points,).

    A point where the rows leave u unbounded, or whose polygon is empty, keeps every row
    (the redundancy is not decided there).
    """
    cx, cu, lower, upper = (np.asarray(v, float) for v in (cx, cu, lower, upper))
    x_box = np.asarray(x_box, float)
    n, r = cx.shape
    # the 2R half-planes a·x + b·u ≤ c: the upper side, then the lower one; an absent side
    # (c = inf) is never violated and always slack
    a = np.concatenate([cx, -cx], axis=1)
    b = np.concatenate([cu, -cu], axis=1)
    c = np.concatenate([upper, -lower], axis=1)
    absent = np.isinf(c)
    c_finite = np.where(absent, 0.0, c)
    vx, vu, count, bounded = _start_box(cx, cu, lower, upper, x_box)
    converged = np.zeros(n, bool)
    # each round clips only the polygons still cut (a polygon that violates no half-plane
    # stays as it is); they are independent, so the vertices are those of clipping all
    active = np.arange(n)
    for _ in range(2 * r + 1):
        value, size = _values(cx[active], cu[active], c_finite[active], vx[active], vu[active])
        worst = np.where(absent[active], -np.inf, value / np.maximum(size, 1e-300))
        k = np.argmax(worst, axis=1)
        rows = np.arange(len(active))
        cut = worst[rows, k] > VIOLATION
        converged[active[~cut]] = True
        active, k = active[cut], k[cut]
        if not len(active):
            break
        clipped = _clip(
            vx[active], vu[active], count[active], a[active, k], b[active, k], c_finite[active, k]
        )
        vx, vu = (_widened(v, clipped[0].shape[1]) for v in (vx, vu))
        vx[active], vu[active] = (_widened(v, vx.shape[1]) for v in clipped[:2])
        count[active] = clipped[2]
    value, size = _values(cx, cu, c_finite, vx, vu)
    slack = (value < -RELATIVE_MARGIN * size) | absent
    implied = slack[:, :r] & slack[:, r:]
    decided = bounded & (count > 0) & converged
    return ~(implied & decided[:, None])


def _values(cx, cu, c, vx, vu):
    """Each half-plane's largest a·x + b·u − c over each polygon's vertices (every column of
    a closed polygon is one of them), and a bound of the size of its terms there,
    |a|·max|x| + |b|·max|u| + |c|. Shapes (n_points, 2R): the upper sides (a, b = cx, cu)
    then the lower ones (a, b = −cx, −cu), whose largest value is minus the upper side's
    smallest (negation is exact, so these are the doubles of forming both products)."""
    # vertex by vertex (a polygon has ~5-10 columns: a running maximum over them is ~3x
    # faster than a reduction along so short an axis, and gives the same doubles)
    top = cx * vx[:, :1] + cu * vu[:, :1]
    bottom = top.copy()
    for j in range(1, vx.shape[1]):
        p = cx * vx[:, j : j + 1] + cu * vu[:, j : j + 1]
        np.maximum(top, p, out=top)
        np.minimum(bottom, p, out=bottom)
    value = np.concatenate([top, -bottom], axis=1) - c
    terms = (
        np.abs(cx) * np.abs(vx).max(axis=1)[:, None] + np.abs(cu) * np.abs(vu).max(axis=1)[:, None]
    )
    size = np.concatenate([terms, terms], axis=1) + np.abs(c)
    return value, size


def _start_box(cx, cu, lower, upper, x_box):
    """The box 0 ≤ x ≤ x_box, u between the tightest bounds any single row puts on u over
    it (implied by the rows, so clipping by all of them gives P itself), as the first
    polygon (closed: see :func:`_clip`); and whether the rows bound u at all."""
    n = len(x_box)
    with np.errstate(divide="ignore", invalid="ignore"):
        ends = []
        for x in (np.zeros(n), x_box):
            one = (lower - cx * x[:, None]) / cu
            two = (upper - cx * x[:, None]) / cu
            ends += [np.minimum(one, two), np.maximum(one, two)]
        strip = np.isfinite(lower) & np.isfinite(upper) & (cu != 0.0)
        u_lo = np.max(np.where(strip, np.minimum(ends[0], ends[2]), -np.inf), axis=1)
        u_hi = np.min(np.where(strip, np.maximum(ends[1], ends[3]), np.inf), axis=1)
    bounded = np.isfinite(u_lo) & np.isfinite(u_hi) & (u_lo <= u_hi)
    u_lo, u_hi = np.where(bounded, u_lo, 0.0), np.where(bounded, u_hi, 0.0)
    zero = np.zeros(n)
    vx = np.column_stack([zero, x_box, x_box, zero, zero])
    vu = np.column_stack([u_lo, u_lo, u_hi, u_hi, u_lo])
    return vx, vu, np.where(bounded, 4, 0), bounded


def _widened(v: np.ndarray, width: int) -> np.ndarray:
    """Closed polygons (see :func:`_clip`) with at least ``width`` columns: the first vertex
    repeated, which closes them as before."""
    if v.shape[1] >= width:
        return v
    return np.concatenate([v, np.repeat(v[:, :1], width - v.shape[1], axis=1)], axis=1)


def _clip(vx, vu, count, a, b, c):
    """Each polygon clipped by its own half-plane a·x + b·u ≤ c (shapes (n_points,); c = inf:
    unchanged). Sutherland–Hodgman: each vertex inside is kept, and where an edge crosses
    the line the crossing is added after its first vertex.

    A polygon is closed: its first ``count`` columns are its vertices in order and every
    column after them repeats the first vertex, so that edge j runs from column j to j + 1.
    """
    n, width = vx.shape[0], vx.shape[1] - 1
    with np.errstate(invalid="ignore"):
        f = a[:, None] * vx + b[:, None] * vu - c[:, None]
    inside = f <= 0.0
    valid = np.arange(width) < count[:, None]
    keep = np.empty((n, 2 * width), bool)
    keep[:, 0::2] = valid & inside[:, :-1]
    cross = valid & (inside[:, :-1] != inside[:, 1:])
    keep[:, 1::2] = cross
    f0, f1 = f[:, :-1], f[:, 1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(cross, f0 / (f0 - f1), 0.0)
    out = []
    for v in (vx, vu):
        o = np.empty((n, 2 * width))
        o[:, 0::2] = v[:, :-1]
        o[:, 1::2] = v[:, :-1] + t * (v[:, 1:] - v[:, :-1])
        out.append(o)
    count = keep.sum(axis=1)
    order = np.argsort(~keep, axis=1, kind="stable")[:, : int(count.max(initial=0)) + 1]
    rows = np.arange(n)[:, None]
    after = np.arange(order.shape[1]) >= count[:, None]
    closed = [np.where(after, o[rows, order[:, :1]], o[rows, order]) for o in out]
    return closed[0], closed[1], count
