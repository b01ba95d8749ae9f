"""Pieces of a timeline: rests, ruckig joint profiles, jerk-limited path profiles."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import ruckig


class JointState(NamedTuple):
    """Where the joints are and how they move at one instant. Each shape (n_joints,)."""

    position_rad: np.ndarray
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray

    @classmethod
    def at_rest(cls, position_rad: np.ndarray) -> JointState:
        n = len(position_rad)
        return cls(np.array(position_rad, float), np.zeros(n), np.zeros(n))


class Piece:
    """A stretch of trajectory in local time [0, duration_s]."""

    duration_s: float

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, ...]:  # q, qd, qdd, qddd
        raise NotImplementedError


@dataclass(frozen=True, eq=False)
class Rest(Piece):
    q: np.ndarray
    duration_s: float

    def evaluate(self, t):
        n = len(t)
        z = np.zeros((n, self.q.size))
        return np.tile(self.q, (n, 1)), z, z.copy(), z.copy()


@dataclass(frozen=True, eq=False)
class RuckigPiece(Piece):
    trajectory: ruckig.Trajectory
    duration_s: float
    dof: int

    def evaluate(self, t):
        n = len(t)
        q = np.empty((n, self.dof))
        qd = np.empty_like(q)
        qdd = np.empty_like(q)
        for i, ti in enumerate(np.clip(t, 0.0, self.trajectory.duration)):
            p, v, a = self.trajectory.at_time(float(ti))
            q[i], qd[i], qdd[i] = p, v, a
        return q, qd, qdd, _ruckig_jerk(self.trajectory, t, self.dof)

    def state(self, t: float) -> JointState:
        p, v, a = self.trajectory.at_time(float(t))
        return JointState(np.array(p), np.array(v), np.array(a))


def _ruckig_jerk(traj: ruckig.Trajectory, t: np.ndarray, dof: int) -> np.ndarray:
    """Jerk of a ruckig trajectory: the constant jerk of the profile phase containing t."""
    out = np.zeros((len(t), dof))
    for d in range(dof):
        prof = traj.profiles[0][d]
        durations, jerks = [], []
        for pre in (prof.brake, prof.accel):
            if pre.duration > 0.0:
                durations += list(pre.t)
                jerks += list(pre.j)
        durations += list(prof.t)
        jerks += list(prof.j)
        ends = np.cumsum(durations)
        idx = np.searchsorted(ends, t, side="right")
        inside = idx < len(jerks)
        out[inside, d] = np.asarray(jerks)[idx[inside]]
    return out


@dataclass(frozen=True, eq=False)
class SProfile:
    """Path parameter s(t): one 1-DoF ruckig profile per path section, end to end.

    Section k runs from ``s_starts[k]`` to ``s_starts[k+1]`` with constant path limits
    (V_k, A_k, J_k) and starts/ends at the boundary path speeds with zero path acceleration.
    ``time_scale`` k >= 1 stretches time uniformly (``\\T``): s(t) = s_1(t/k).
    """

    s_starts: np.ndarray  # (m+1,)
    t_starts: np.ndarray  # (m+1,)
    sections: tuple  # m ruckig trajectories (1 DoF, local position from 0)
    time_scale: float = 1.0
    v_start: float = 0.0  # path speed at s_starts[0]

    @property
    def length(self) -> float:
        return float(self.s_starts[-1])

    @property
    def duration_s(self) -> float:
        return float(self.t_starts[-1]) * self.time_scale

    def evaluate(self, t: np.ndarray):
        k = self.time_scale
        tl = np.clip(np.asarray(t, float) / k, 0.0, self.t_starts[-1])
        sec = np.clip(
            np.searchsorted(self.t_starts, tl, side="right") - 1, 0, len(self.sections) - 1
        )
        s = np.empty(len(tl))
        sd = np.empty(len(tl))
        sdd = np.empty(len(tl))
        sddd = np.zeros(len(tl))
        for j in np.unique(sec):
            m = sec == j
            tj = tl[m] - self.t_starts[j]
            traj = self.sections[j]
            vals = np.array([traj.at_time(float(x)) for x in tj]).reshape(len(tj), 3)
            s[m] = self.s_starts[j] + vals[:, 0]
            sd[m], sdd[m] = vals[:, 1], vals[:, 2]
            sddd[m] = _ruckig_jerk(traj, tj, 1)[:, 0]
        return (np.clip(s, 0.0, self.length), sd / k, sdd / k**2, sddd / k**3)

    def time_at(self, s_target: float) -> float:
        """First time s(t) >= s_target (bisection; s is non-decreasing)."""
        lo, hi = 0.0, self.duration_s
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if self._position_at(mid) >= s_target:
                hi = mid
            else:
                lo = mid
        return hi

    def _position_at(self, t: float) -> float:
        """s(t) for one instant: :meth:`evaluate`'s position in scalar arithmetic (the same
        operations, so the same double), without its array set-up."""
        k = self.time_scale
        tl = min(max(float(t) / k, 0.0), float(self.t_starts[-1]))
        j = int(np.searchsorted(self.t_starts, tl, side="right")) - 1
        j = min(max(j, 0), len(self.sections) - 1)
        s = float(self.s_starts[j]) + self.sections[j].at_time(tl - float(self.t_starts[j]))[0][0]
        return min(max(s, 0.0), self.length)


@dataclass(frozen=True, eq=False)
class PathPiece(Piece):
    spline: object  # scipy BSpline q(s)
    derivatives: tuple  # (q', q'', q''') splines
    profile: SProfile
    duration_s: float

    def evaluate(self, t):
        s, sd, sdd, sddd = self.profile.evaluate(np.asarray(t, float))
        d1, d2, d3 = (d(s) for d in self.derivatives)
        q = self.spline(s)
        qd = d1 * sd[:, None]
        qdd = d1 * sdd[:, None] + d2 * (sd * sd)[:, None]
        qddd = d1 * sddd[:, None] + 3.0 * d2 * (sd * sdd)[:, None] + d3 * (sd**3)[:, None]
        return q, qd, qdd, qddd

    def state(self, t: float) -> JointState:
        q, qd, qdd, _ = self.evaluate(np.array([t]))
        return JointState(q[0], qd[0], qdd[0])
