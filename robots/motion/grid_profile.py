"""A path parameter s(t) through states on a grid: one quintic in time per grid interval."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


def quintic_coefficients(p0, v0, a0, p1, v1, a1, h) -> np.ndarray:
    """Coefficients c0..c5 of the quintic in local time τ ∈ [0, h] with position, velocity
    and acceleration (p0, v0, a0) at τ = 0 and (p1, v1, a1) at τ = h (arrays). Shape (n, 6)."""
    dp = p1 - p0
    h2, h3 = h * h, h * h * h
    c3 = (20.0 * dp - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h2) / (2.0 * h3)
    c4 = (-30.0 * dp + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h2) / (2.0 * h3 * h)
    c5 = (12.0 * dp - 6.0 * (v1 + v0) * h - (a0 - a1) * h2) / (2.0 * h3 * h2)
    return np.column_stack([p0, v0, 0.5 * a0, c3, c4, c5])


@dataclass(frozen=True, eq=False)
class GridProfile:
    """Path parameter s(t) through (s, ṡ, s̈) at grid nodes, reached at times ``t_nodes``.

    Between nodes i and i+1, s(t) is the quintic that meets both nodes' position, speed and
    acceleration (:func:`quintic_coefficients`), so s, ṡ and s̈ are continuous and the jerk
    s⃛ is finite everywhere (it may step at a node). Same interface as
    :class:`robots.motion.pieces.SProfile`: ``time_scale`` k >= 1 stretches time uniformly
    (``\\T``): s(t) = s_1(t/k).
    """

    s_nodes: np.ndarray  # (n+1,) [path units]
    t_nodes: np.ndarray  # (n+1,) [s], t_nodes[0] = 0
    sd_nodes: np.ndarray  # (n+1,) [path units/s]
    sdd_nodes: np.ndarray  # (n+1,) [path units/s²]
    time_scale: float = 1.0

    @cached_property
    def _coeffs(self) -> np.ndarray:
        """The quintics' coefficients, shape (n, 6), built on first use: a grid law's passes
        make a profile per pass and compare their durations, and only the fastest is
        evaluated (cached_property writes the instance's __dict__, which a frozen dataclass
        allows)."""
        h = np.diff(self.t_nodes)
        s, sd, sdd = self.s_nodes, self.sd_nodes, self.sdd_nodes
        return quintic_coefficients(s[:-1], sd[:-1], sdd[:-1], s[1:], sd[1:], sdd[1:], h)

    @cached_property
    def _columns(self) -> tuple[np.ndarray, ...]:
        """Each coefficient, and each multiple of one the derivatives use, as its own
        contiguous column, built once for every :meth:`evaluate`: c0 … c5, 2c2, 3c3, 4c4,
        6c3, 12c4, 24c4, 120c5 (the doubles n·c[i, j] gives per sample)."""
        c = np.ascontiguousarray(self._coeffs.T)
        multiples = ((2, 2), (3, 3), (4, 4), (6, 3), (12, 4), (24, 4), (120, 5))
        return (*c, *(m * c[j] for m, j in multiples))

    @property
    def v_start(self) -> float:
        """Path speed at the first node [path units/s] (unscaled, as SProfile's)."""
        return float(self.sd_nodes[0])

    @property
    def length(self) -> float:
        return float(self.s_nodes[-1])

    @property
    def duration_s(self) -> float:
        return float(self.t_nodes[-1]) * self.time_scale

    def stretched(self, c: float) -> GridProfile:
        """The same profile run c times slower: ṡ/c, s̈/c² at the same nodes."""
        return GridProfile(
            self.s_nodes,
            self.t_nodes * c,
            self.sd_nodes / c,
            self.sdd_nodes / c**2,
            self.time_scale,
        )

    def evaluate(self, t: np.ndarray, snap: bool = False):
        """(s, ṡ, s̈, s⃛) at times ``t`` [s] (and s⁗ if ``snap``), clipped to the profile."""
        k = self.time_scale
        tl = np.clip(np.asarray(t, float) / k, 0.0, self.t_nodes[-1])
        i = np.clip(np.searchsorted(self.t_nodes, tl, side="right") - 1, 0, len(self.t_nodes) - 2)
        tau = tl - self.t_nodes.take(i)
        columns = self._columns
        c0, c1, c2, c3, c4, c5, c2x2, c3x3, c4x4, c3x6, c4x12, c4x24 = (
            col.take(i) for col in columns[:12]
        )
        s = c0 + tau * (c1 + tau * (c2 + tau * (c3 + tau * (c4 + tau * c5))))
        sd = c1 + tau * (c2x2 + tau * (c3x3 + tau * (c4x4 + tau * 5 * c5)))
        sdd = c2x2 + tau * (c3x6 + tau * (c4x12 + tau * 20 * c5))
        sddd = c3x6 + tau * (c4x24 + tau * 60 * c5)
        out = (np.clip(s, 0.0, self.length), sd / k, sdd / k**2, sddd / k**3)
        if snap:
            return (*out, (c4x24 + columns[12].take(i) * tau) / k**4)
        return out

    def time_at(self, s_target: float) -> float:
        """First time s(t) >= s_target [s] (bisection inside the node interval; s is
        non-decreasing)."""
        i = int(np.searchsorted(self.s_nodes, s_target, side="left")) - 1
        i = min(max(i, 0), len(self.s_nodes) - 2)
        lo, hi = float(self.t_nodes[i]), float(self.t_nodes[i + 1])
        c = self._coeffs[i]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            tau = mid - float(self.t_nodes[i])
            s = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))))
            if s >= s_target:
                hi = mid
            else:
                lo = mid
        return hi * self.time_scale
