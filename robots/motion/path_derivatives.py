"""The joint path's derivatives q′, q″, q‴, q⁗ at many path parameters in one pass."""

from __future__ import annotations

import math

import numpy as np

from robots.errors import MotionError


class PathDerivatives:
    """q′(s) … q⁗(s) of a joint spline from local polynomial coefficients per knot interval.

    On knot interval i, q′ (a B-spline of degree k) is the polynomial
    q′(x_i + h) = Σ_{m=0..k} c_m·h^m with c_m = q′⁽ᵐ⁾(x_i)/m! for m < k (the derivative
    splines at the left knot) and c_k = (q′⁽ᵏ⁻¹⁾(x_{i+1}) − q′⁽ᵏ⁻¹⁾(x_i))/(Δ_i·k!) (q′⁽ᵏ⁻¹⁾ is
    linear on the interval and continuous across simple knots). :meth:`at` finds each
    sample's interval once and evaluates all four derivatives by Horner's rule, instead of a
    de Boor evaluation of four derivative splines; derivatives above q′'s degree are zero.

    Args:
        derivs: q′, q″, q‴ as SciPy BSplines of one joint spline (q″ and q‴ the derivatives of
            q′), with strictly increasing knots inside its base interval.

    Raises:
        MotionError: repeated knots inside the base interval (q′⁽ᵏ⁻¹⁾ could jump there).
    """

    def __init__(self, derivs) -> None:
        d1 = derivs[0]
        k, t = d1.k, d1.t
        n = len(t) - k - 1  # the coefficients of SciPy's derivative splines may be padded
        breaks = np.asarray(t[k : n + 1], float)
        if np.any(np.diff(breaks) <= 0.0):
            raise MotionError("PathDerivatives: a joint spline with repeated interior knots")
        # q′ and its derivatives up to order k − 1 at every knot: the given splines, then
        # derivatives of the last of them
        ders = list(derivs[: min(k, 3)])
        while len(ders) < k:
            ders.append(ders[-1].derivative(1))
        vals = [np.asarray(d(breaks), float) for d in ders]
        width = np.diff(breaks)[:, None]
        c = [v[:-1] / math.factorial(m) for m, v in enumerate(vals)]
        c.append((vals[-1][1:] - vals[-1][:-1]) / width / math.factorial(k))
        # the Taylor coefficients of q⁽ʳ⁺¹⁾, r = 0..3, lowest power first, one after the other
        orders = []
        for r in range(4):
            orders.append(
                [c[j + r] * (math.factorial(j + r) / math.factorial(j)) for j in range(k + 1 - r)]
            )
        self.breaks = breaks
        self.dof = c[0].shape[1]
        self._orders = [len(o) for o in orders]
        # one contiguous (intervals, dof) table per coefficient: a sample's coefficient is a
        # gather of one row (a gather from one table of all of them costs twice as much here)
        self._tables = [np.ascontiguousarray(col) for o in orders for col in o]

    def at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q′, q″, q‴, q⁗) at path parameters ``s`` (inside the spline's base interval).
        Each shape (len(s), dof)."""
        s = np.asarray(s, float)
        i = np.clip(np.searchsorted(self.breaks, s, side="right") - 1, 0, len(self.breaks) - 2)
        # h once per joint column: a product with an (n, 1) column broadcast over the dof
        # columns runs ~4x slower than one of equal shapes, and Horner's rule takes ~10 of them
        h = np.repeat((s - self.breaks[i])[:, None], self.dof, axis=1)
        out, first = [], 0
        for m in self._orders:
            if m <= 0:
                out.append(np.zeros((len(s), self.dof)))
                continue
            q = self._tables[first + m - 1].take(i, axis=0)
            for j in range(first + m - 2, first - 1, -1):
                q *= h
                q += self._tables[j].take(i, axis=0)
            out.append(q)
            first += m
        return out[0], out[1], out[2], out[3]
