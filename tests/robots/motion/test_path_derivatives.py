"""q′ … q⁗ of a joint spline in one pass (robots/motion/path_derivatives.py)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import BSpline, make_interp_spline

from robots.errors import MotionError
from robots.motion.path_derivatives import PathDerivatives


def random_spline(rng, k: int, n_knots: int = 60, dof: int = 6):
    """An interpolating spline of degree k through random joint values at random,
    non-uniform knots (spacings from 0.1 to 10 units: ratios up to 100 between neighbours)."""
    s = np.concatenate([[0.0], np.cumsum(rng.uniform(0.1, 10.0, n_knots - 1))])
    return make_interp_spline(s, rng.normal(size=(n_knots, dof)), k=k)


@pytest.mark.parametrize("k", [5, 3])
def test_one_pass_derivatives_equal_scipys_derivative_splines(rng, k):
    # At random points, every knot and both ends, the four derivatives equal SciPy's de Boor
    # evaluation of the derivative splines, to 1e-12 of each derivative's largest magnitude
    # (round-off of two evaluations of the same piecewise polynomial: Horner from the left
    # knot against de Boor's recursion; a wrong coefficient or interval is off by O(1)).
    # Degree 3: q⁗ is zero and q‴ steps at the knots (the sample at a knot takes the
    # interval on its right, as SciPy does).
    for _ in range(5):
        spline = random_spline(rng, k)
        derivs = [spline.derivative(m) for m in (1, 2, 3)]
        lo, hi = spline.t[k], spline.t[-k - 1]
        s = np.concatenate([rng.uniform(lo, hi, 4000), spline.t[k:-k], [lo, hi]])
        got = PathDerivatives(derivs).at(s)
        for m, value in enumerate(got, start=1):
            expected = spline.derivative(m)(s) if m <= k else np.zeros_like(value)
            scale = max(float(np.max(np.abs(expected))), 1e-300)
            assert value.shape == expected.shape
            assert np.max(np.abs(value - expected)) <= 1e-12 * scale, m


def test_repeated_interior_knot_is_refused(rng):
    # A double knot lets q⁗ jump there, which the linear top coefficient would smear.
    t = np.r_[[0.0] * 6, 1.0, 2.0, 2.0, 3.0, [4.0] * 6]
    spline = BSpline(t, rng.normal(size=(len(t) - 6, 2)), 5)
    with pytest.raises(MotionError, match="repeated interior knots"):
        PathDerivatives([spline.derivative(m) for m in (1, 2, 3)])
