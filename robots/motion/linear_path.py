"""Linear TCP paths: straight line and slerp, IK at dense knots, C³ septic corner blends."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from robots.errors import MotionError
from robots.motion.settings import LINE_KNOT_SPACING, ORIENTATION_LENGTH_M_PER_RAD


def _exp3(w: np.ndarray) -> np.ndarray:
    """Rodrigues for rotation vectors. Shape (n, 3) -> (n, 3, 3)."""
    th = np.linalg.norm(w, axis=1)
    small = th < 1e-12
    ths = np.where(small, 1.0, th)
    k = w / ths[:, None]
    kx = np.zeros((len(w), 3, 3))
    kx[:, 0, 1], kx[:, 0, 2] = -k[:, 2], k[:, 1]
    kx[:, 1, 0], kx[:, 1, 2] = k[:, 2], -k[:, 0]
    kx[:, 2, 0], kx[:, 2, 1] = -k[:, 1], k[:, 0]
    s = np.where(small, 0.0, np.sin(th))[:, None, None]
    c = np.where(small, 0.0, 1.0 - np.cos(th))[:, None, None]
    return np.eye(3)[None] + s * kx + c * (kx @ kx)


# Septic Hermite basis on u in [0, 1]: value or slope at one end, zero 2nd and 3rd derivatives
# at both, so a corner joins its lines with continuous curvature and continuous jerk (C³).
def _h0(u, p=None):
    """h0(u); ``p``: u³ … u⁶, if known (u⁷ is one pow more)."""
    _, p4, p5, p6 = _powers(u) if p is None else p
    return 1 - 35 * p4 + 84 * p5 - 70 * p6 + 20 * u**7


def _h1(u):
    return u - 20 * u**4 + 45 * u**5 - 36 * u**6 + 10 * u**7


def _h4(u):
    return -_h1(1 - u)


def _h5(u):
    return _h0(1 - u)


def _powers(u):
    """u³, u⁴, u⁵, u⁶: the powers the slope polynomials share (each is one pow, as before)."""
    return u**3, u**4, u**5, u**6


def _dh0(u, p=None):
    p3, p4, p5, p6 = _powers(u) if p is None else p
    return -140 * p3 + 420 * p4 - 420 * p5 + 140 * p6


def _dh1(u, p=None):
    p3, p4, p5, p6 = _powers(u) if p is None else p
    return 1 - 80 * p3 + 225 * p4 - 216 * p5 + 70 * p6


def _dh4(u, p=None):
    """dh4/du at u; ``p``: the powers of 1 − u, if known."""
    return _dh1(1 - u, p)


def _dh5(u, p=None):
    """dh5/du at u; ``p``: the powers of 1 − u, if known."""
    return -_dh0(1 - u, p)


@dataclass(frozen=True, eq=False)
class LinearPath:
    """TCP path of a run of linear moves joined by fly-by corners, in a path parameter s.

    s runs over [0, length]; line k spans ``ell[k]`` units (its length in m, or
    ORIENTATION_LENGTH_M_PER_RAD·angle if it mostly turns). Corner k at point k+1 replaces
    ``e_in[k]`` units of line k and ``e_out[k]`` of line k+1 by a septic blend
    P(u) = B − a(u)·r·u1 + b(u)·r·u2 (C³ with both lines), orientation
    R(u) = R_B·exp(a·r/L1·ω_back)·exp(b·r/L2·ω_fwd).

    Attributes:
        points: TCP positions, start then every target [m]. Shape (n+1, 3).
        rotations: TCP orientations. Shape (n+1, 3, 3).
        radii: corner radius at each interior point [m]. Shape (n-1,).
        v_tcp, v_ori: speed limits of each line [m/s, rad/s]. Shape (n,).
    """

    points: np.ndarray
    rotations: np.ndarray
    radii: np.ndarray
    v_tcp: np.ndarray
    v_ori: np.ndarray
    lengths: np.ndarray = field(init=False)
    angles: np.ndarray = field(init=False)
    ell: np.ndarray = field(init=False)
    s_points: np.ndarray = field(init=False)
    e_in: np.ndarray = field(init=False)
    e_out: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        d = np.diff(self.points, axis=0)
        lengths = np.linalg.norm(d, axis=1)
        angles = np.array(
            [
                np.linalg.norm(pin.log3(a.T @ b))
                for a, b in zip(self.rotations[:-1], self.rotations[1:], strict=True)
            ]
        )
        ell = np.maximum(lengths, ORIENTATION_LENGTH_M_PER_RAD * angles)
        if np.any(ell <= 0.0):
            raise MotionError("LinearPath: a line of zero length and zero rotation")
        r = np.asarray(self.radii, float)
        if r.size and (np.any(r <= 0) or np.any(lengths[:-1] <= 0) or np.any(lengths[1:] <= 0)):
            raise MotionError("LinearPath: corners need r > 0 and lines of non-zero length")
        e_in = r * ell[:-1] / np.where(lengths[:-1] > 0, lengths[:-1], 1.0)
        e_out = r * ell[1:] / np.where(lengths[1:] > 0, lengths[1:], 1.0)
        s_points = np.concatenate([[0.0], np.cumsum(ell)])
        for name, v in (
            ("lengths", lengths),
            ("angles", angles),
            ("ell", ell),
            ("s_points", s_points),
            ("e_in", e_in),
            ("e_out", e_out),
        ):
            object.__setattr__(self, name, v)
        entry, exit_ = s_points[1:-1] - e_in, s_points[1:-1] + e_out
        # _locate finds a sample's corner by one search over the entries, which is the last
        # corner whose span holds it (as a scan of every corner) when entries rise and exits
        # do not fall; the planner's radii (at most half of both lines) keep that order, and
        # so do touching corners, which overlap by a rounding (~1e-16)
        if np.any(np.diff(entry) <= 0.0) or np.any(np.diff(exit_) < 0.0):
            raise MotionError("LinearPath: corner zones out of order (a radius beyond its line)")
        # what speed_limit needs of each line and corner, computed once (the same doubles it
        # computed per sample before, gathered per sample now)
        v_tcp, v_ori = np.asarray(self.v_tcp, float), np.asarray(self.v_ori, float)
        with np.errstate(divide="ignore"):
            line_limit = np.minimum(v_tcp * ell / lengths, v_ori * ell / angles)
        sigma = e_in + e_out
        corner = {
            "entry": entry,
            "exit": exit_,
            "sigma": sigma,
            "alpha": sigma / e_in,
            "beta": sigma / e_out,
            "u1": (self.points[1:-1] - self.points[:-2]) / lengths[:-1][:, None],
            "u2": (self.points[2:] - self.points[1:-1]) / lengths[1:][:, None],
            "angle_in": angles[:-1],
            "length_in": lengths[:-1],
            "angle_out": angles[1:],
            "length_out": lengths[1:],
            "v_tcp": v_tcp[:-1],
            "dv_tcp": v_tcp[1:] - v_tcp[:-1],
            "v_ori": v_ori[:-1],
            "dv_ori": v_ori[1:] - v_ori[:-1],
        }
        object.__setattr__(self, "_line_limit", line_limit)
        object.__setattr__(self, "_corner", corner)

    @property
    def length(self) -> float:
        return float(self.s_points[-1])

    def corner_spans(self) -> list[tuple[float, float]]:
        """[s_entry, s_exit] of each corner."""
        return [
            (self.s_points[k + 1] - self.e_in[k], self.s_points[k + 1] + self.e_out[k])
            for k in range(len(self.radii))
        ]

    def _locate(self, s: np.ndarray):
        """Per s: (kind 0 line / 1 corner, index): the corner whose open span (entry, exit)
        holds s, else the line of s."""
        kind = np.zeros(len(s), int)
        idx = np.clip(np.searchsorted(self.s_points, s, side="right") - 1, 0, len(self.ell) - 1)
        entry = self._corner["entry"]
        if len(entry):
            k = np.searchsorted(entry, s, side="left") - 1  # the last entry below s
            kk = np.maximum(k, 0)
            inside = (k >= 0) & (s < self._corner["exit"][kk])
            kind[inside] = 1
            idx[inside] = kk[inside]
        return kind, idx

    def poses(self, s: np.ndarray) -> np.ndarray:
        """Base -> TCP poses at path parameters s. Shape (n, 4, 4)."""
        s = np.clip(np.asarray(s, float), 0.0, self.length)
        kind, idx = self._locate(s)
        out = np.tile(np.eye(4), (len(s), 1, 1))
        line = kind == 0
        if np.any(line):
            k = idx[line]
            lam = ((s[line] - self.s_points[k]) / self.ell[k])[:, None]
            p0, p1 = self.points[k], self.points[k + 1]
            out[line, :3, 3] = p0 + lam * (p1 - p0)
            w = np.array([pin.log3(self.rotations[j].T @ self.rotations[j + 1]) for j in k])
            out[line, :3, :3] = self.rotations[k] @ _exp3(lam * w)
        corner = ~line
        if np.any(corner):
            k = idx[corner]
            a, b = self._blend(s[corner], k)
            rr = self.radii[k][:, None]
            pb = self.points[k + 1]
            u1 = (pb - self.points[k]) / self.lengths[k][:, None]
            u2 = (self.points[k + 2] - pb) / self.lengths[k + 1][:, None]
            out[corner, :3, 3] = pb - a[:, None] * rr * u1 + b[:, None] * rr * u2
            rb = self.rotations[k + 1]
            wb = np.array([pin.log3(self.rotations[j + 1].T @ self.rotations[j]) for j in k])
            wf = np.array([pin.log3(self.rotations[j + 1].T @ self.rotations[j + 2]) for j in k])
            ca = (a * self.radii[k] / self.lengths[k])[:, None]
            cb = (b * self.radii[k] / self.lengths[k + 1])[:, None]
            out[corner, :3, :3] = rb @ _exp3(ca * wb) @ _exp3(cb * wf)
        return out

    def _corner_u(self, s: np.ndarray, k: np.ndarray):
        """(u, α, β, σ) of s inside corner k: u ∈ [0, 1] over its σ = e_in + e_out units,
        α = σ/e_in, β = σ/e_out."""
        s_entry = self.s_points[k + 1] - self.e_in[k]
        sigma = self.e_in[k] + self.e_out[k]
        return (s - s_entry) / sigma, sigma / self.e_in[k], sigma / self.e_out[k], sigma

    def _blend(self, s: np.ndarray, k: np.ndarray):
        """a(u), b(u) inside corner k."""
        u, alpha, beta, _ = self._corner_u(s, k)
        return _h0(u) - alpha * _h1(u), _h5(u) + beta * _h4(u)

    def speed_limit(self, s: np.ndarray) -> np.ndarray:
        """Largest ṡ that keeps TCP speed ≤ v_tcp and reorientation ≤ v_ori [units/s].

        Inside a corner the limits change smoothly from one line's to the next (the speed
        change happens in the corner path, as in the controller). The line and corner
        constants are the construction's (``_line_limit``, ``_corner``), and the powers of u
        and 1 − u are shared by the slope polynomials and the weight: the doubles of the
        per-sample formula, at about half its cost.
        """
        s = np.asarray(s, float)
        kind, idx = self._locate(s)
        out = self._line_limit[idx]
        corner = kind == 1
        if np.any(corner):
            k = idx[corner]
            c = self._corner
            u = (s[corner] - c["entry"][k]) / c["sigma"][k]
            w = 1 - u
            pu, pw = _powers(u), _powers(w)
            sigma = c["sigma"][k]
            da = (_dh0(u, pu) - c["alpha"][k] * _dh1(u, pu)) / sigma
            db = (_dh5(u, pw) + c["beta"][k] * _dh4(u, pw)) / sigma
            rr = self.radii[k]
            dp = np.linalg.norm(
                -da[:, None] * rr[:, None] * c["u1"][k] + db[:, None] * rr[:, None] * c["u2"][k],
                axis=1,
            )
            dth = (
                np.abs(da) * rr * c["angle_in"][k] / c["length_in"][k]
                + np.abs(db) * rr * c["angle_out"][k] / c["length_out"][k]
            )
            uc = np.clip(u, 0.0, 1.0)
            wgt = _h5(uc) if np.any(uc != u) else _h0(w, pw)
            vt = c["v_tcp"][k] + c["dv_tcp"][k] * wgt
            vo = c["v_ori"][k] + c["dv_ori"][k] * wgt
            with np.errstate(divide="ignore"):
                out[corner] = np.minimum(vt / dp, np.where(dth > 0, vo / dth, np.inf))
        return out

    def knots(self) -> np.ndarray:
        """Path parameters of the IK knots: ~4 mm on lines, 24 per corner."""
        pieces = []
        spans = self.corner_spans()
        starts = [0.0] + [b for _, b in spans]
        ends = [a for a, _ in spans] + [self.length]
        for k, (a, b) in enumerate(zip(starts, ends, strict=True)):
            n = max(8, int(math.ceil((b - a) / LINE_KNOT_SPACING)))
            pieces.append(np.linspace(a, b, n + 1))
            if k < len(spans):
                pieces.append(np.linspace(spans[k][0], spans[k][1], 25)[1:-1])
        knots = np.unique(np.concatenate(pieces))
        # where two corners touch, the first one's end and the next one's start are the same
        # point in two roundings (1e-16 m apart): one knot, not two, or the joint spline
        # through them rings (q‴ ~ 4e7 rad/m³) or its collocation matrix is singular
        return knots[np.concatenate([[True], np.diff(knots) > 1e-9])]
