"""The grid law's LP (robots/motion/grid_lp.py): its matrix, and how HiGHS solves it.

(The passes' optima against the whole LP's, on laws the planner makes, are in
test_jerk_law.py.)
"""

from __future__ import annotations

import numpy as np
import pytest

from robots.motion.grid_lp import GridLP

DOF = 6


def synthetic_inputs(rng, n: int = 40):
    """GridLP's inputs on an uneven grid of n intervals: random path derivatives, node rows
    (2 per joint, ~30 % of them facets) and bounds (the assembly does not depend on their
    values, only on their shapes)."""
    s = np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, n)]) * 1e-2
    d1, d2, d3 = (rng.normal(size=(n + 1, DOF)) for _ in range(3))
    rows = 2 * DOF
    cx, cu = rng.normal(size=(n + 1, rows)), rng.normal(size=(n + 1, rows))
    lower, upper = -rng.uniform(1.0, 2.0, (n + 1, rows)), rng.uniform(1.0, 2.0, (n + 1, rows))
    facet = rng.random((n + 1, rows)) < 0.3
    x_top = rng.uniform(1.0, 4.0, n + 1)
    jerk = rng.uniform(10.0, 20.0, DOF)
    return s, d1, d2, d3, jerk, x_top, (cx, cu, lower, upper, facet)


def unscaled_dense(lp: GridLP) -> np.ndarray:
    """The matrix HiGHS gets (CSC), each row divided by its scale, as a dense array."""
    indptr, index, data = lp.matrix
    a = np.zeros((len(lp.row_lower), len(indptr) - 1))
    column = np.repeat(np.arange(len(indptr) - 1), np.diff(indptr))
    a[index, column] = data / lp.row_scale[index]
    return a


def expected_rows(lp: GridLP, inputs, from_rest: bool, second_order: bool, x, u):
    """Each row family of the module docstrings evaluated at (x, u) from GridLP's inputs:
    [(rows, values)]."""
    s, d1, d2, d3, _, _, (cx, cu, _, _, facet) = inputs
    n, dl = len(s) - 1, np.diff(s)
    node, row = [], []
    for j in range(0, cx.shape[1], DOF):
        k, r = np.nonzero(facet[:, j : j + DOF])
        node.append(k)
        row.append(r + j)
    node, row = np.concatenate(node), np.concatenate(row)
    nodes = lp.node_row0 + np.arange(len(node))
    got = [(nodes, cx[node, row] * x[node] + cu[node, row] * u[node])]
    if second_order:
        i = np.arange(n)
        return got + [(i, x[i + 1] - x[i] - 2.0 * dl * u[i])]
    i = np.arange(1 if from_rest else 0, n - 1)
    got += [
        ([0, 1], [u[0], u[n]]),
        (2 + np.arange(len(i)), x[i + 1] - x[i] - dl[i] * (u[i] + u[i + 1])),
    ]
    rest = 2 + len(i)
    if from_rest:
        got.append(([rest], [x[1] - 1.5 * dl[0] * u[1]]))
        rest += 1
    got.append(([rest], [x[n - 1] + 1.5 * dl[-1] * u[n - 1]]))
    mid = 0.5 * (x[i] + x[i + 1]) + 0.25 * dl[i] * (u[i] - u[i + 1])
    got.append((lp.n_equalities + np.arange(len(i)), mid))
    # jerk rows q′w + 3q″u + q‴x, per joint: at the start, then the end, of each general
    # interval; the pure jerk phases from rest (w = u_1/(3Δ_0)) and to rest
    w = ((u[i + 1] - u[i]) / dl[i])[:, None]
    jerk = [
        d1[i] * w + 3.0 * d2[i] * u[i, None] + d3[i] * x[i, None],
        d1[i + 1] * w + 3.0 * d2[i + 1] * u[i + 1, None] + d3[i + 1] * x[i + 1, None],
    ]
    if from_rest:
        w0 = u[1] / (3.0 * dl[0])
        jerk += [d1[0] * w0, d1[1] * w0 + 3.0 * d2[1] * u[1] + d3[1] * x[1]]
    m, wn = n - 1, -u[n - 1] / (3.0 * dl[-1])
    jerk += [d1[m] * wn + 3.0 * d2[m] * u[m] + d3[m] * x[m], d1[n] * wn]
    return got + [(lp.jerk_rows, np.concatenate([np.ravel(v) for v in jerk]))]


@pytest.mark.parametrize("from_rest", [True, False])
@pytest.mark.parametrize("second_order", [True, False])
def test_matrix_is_the_rows_as_written(rng, from_rest, second_order):
    # The matrix, assembled from blocks of rows straight into CSC and CSR arrays, is the LP
    # of the module docstrings: every row at a random (x, u) equals its family's formula
    # evaluated here from GridLP's inputs, to 1e-12 (sums of 2-4 products of order-1..100
    # numbers in another order, divided by a power of 2: round-off ~1e-14), and the rows
    # formulas name are all the rows. HiGHS gets it in canonical CSC form (rows strictly
    # ascending in each column, so no duplicate entry), and the inequality rows' CSR (the
    # lazy rows' test) is the same matrix, exactly.
    inputs = synthetic_inputs(rng)
    lp = GridLP(*inputs[:6], from_rest, inputs[6], second_order)
    indptr, index, _ = lp.matrix
    assert all(
        np.all(np.diff(index[a:b]) > 0) for a, b in zip(indptr[:-1], indptr[1:], strict=True)
    )
    a = unscaled_dense(lp)
    x, u = rng.normal(size=lp.nx), rng.normal(size=lp.nx)
    act = a @ np.r_[x, u]
    named = np.zeros(len(act), int)
    for rows, values in expected_rows(lp, inputs, from_rest, second_order, x, u):
        np.testing.assert_allclose(act[rows], values, rtol=1e-12, atol=1e-12)
        named[rows] += 1
    assert np.all(named == 1)
    if not second_order:
        assert np.array_equal(lp.lazy_matrix.toarray(), a[lp.lazy_rows])
        assert np.all(lp.row_scale == np.exp2(-np.floor(np.log2(np.max(np.abs(a), axis=1)))))
