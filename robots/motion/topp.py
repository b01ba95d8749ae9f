"""TOPP-RA proposals of section limits (top speed, path accelerations) for a linear path."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robots.model.dynamic_limits import PathTorque
from robots.motion.linear_path import LinearPath
from robots.motion.move_limits import MoveLimits
from robots.motion.scurve import rest_to_rest_time
from robots.motion.section import profile_stretch, section_profile
from robots.motion.settings import DERIVATIVE_MARGIN, TORQUE_CHECK_SHARE


def _rung_time(length: float, limits) -> float:
    """Rest-to-rest S-curve time of a section under (V, A_up, A_down, J) (min of A_up, A_down)."""
    v, a_up, a_down, j = limits
    return float(rest_to_rest_time(length, np.array([v]), min(a_up, a_down), j)[0])


#: Share of the joint acceleration limits TOPP-RA may use when it proposes section limits;
#: the rest is room for what the jerk-limited S-curve adds [choice: of 0.7/0.8/0.9/1.0 the
#: fastest on the 1.1 m MoveL of scripts/bench_motion_topp.py at v1000 (1.31 x the bound,
#: 1.34-1.37 with the others); every value keeps the limits, the check in step 4 sees to it].
TOPP_ACCELERATION_SHARE = 0.9
#: TOPP-RA grid spacing [path units] (at least 6 intervals per section).
TOPP_GRID_SPACING = 0.01
#: Fractions of the TOPP-RA proposal's speed and accelerations combined into the candidate
#: limits of a section (see :func:`limit_candidates`).
_FRACTIONS_V = np.array([1.0, 0.85, 0.7])
_FRACTIONS_A = np.array([1.0, 0.6, 0.35])


@dataclass(frozen=True, eq=False)
class ToppLaw:
    """TOPP-RA time-optimal law on a grid: ṡ at the grid points, s̈ on the intervals."""

    grid: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray

    def over(self, a: float, b: float) -> tuple[float, float, float]:
        """Top speed, largest acceleration and largest deceleration on [a, b]."""
        i0 = max(int(np.searchsorted(self.grid, a, side="right")) - 1, 0)
        i1 = min(int(np.searchsorted(self.grid, b, side="left")), len(self.grid) - 1)
        sdd = self.sdd[i0 : max(i1, i0 + 1)]
        return (
            float(np.max(self.sd[i0 : i1 + 1])),
            float(max(np.max(sdd), 0.0)),
            float(max(-np.min(sdd), 0.0)),
        )


def topp_law(path: LinearPath, spline, derivs, lim: MoveLimits) -> ToppLaw | None:
    """TOPP-RA (toppra) rest-to-rest time-optimal law of the path, without a jerk limit.

    Constraints: joint velocity ≤ v_max, joint acceleration ≤ TOPP_ACCELERATION_SHARE·a_max,
    and ṡ ≤ the TCP-speed/reorientation limit of :meth:`LinearPath.speed_limit`, as a
    varying velocity limit on an extra path coordinate equal to s. None if TOPP-RA finds no
    law (the sections then use their sound limits only).
    """
    import toppra  # here: the import costs ~0.3 s, and only linear moves need it

    toppra.setup_logging("WARNING")
    length = path.length
    dof = lim.max_velocity_rad_s.size

    class _Augmented(toppra.interpolator.AbstractGeometricPath):
        def __call__(self, ss, order=0):
            ss = np.atleast_1d(np.asarray(ss, float))
            if order == 0:
                return np.column_stack([spline(ss), ss])
            extra = np.ones_like(ss) if order == 1 else np.zeros_like(ss)
            return np.column_stack([derivs[order - 1](ss), extra])

        @property
        def dof(self):
            return dof + 1

        @property
        def path_interval(self):
            return np.array([0.0, length])

    n = int(min(max(math.ceil(length / TOPP_GRID_SPACING), 40), 400))
    grid = np.unique(
        np.concatenate(
            [
                np.linspace(0.0, length, n + 1),
                *[np.linspace(a, b, 7) for a, b in path.corner_spans()],
            ]
        )
    )
    # The TCP/orientation limit at the grid points (toppra asks for the grid points only);
    # the smallest over the neighbouring interval, since the law runs between them.
    v_grid = np.minimum(path.speed_limit(grid), 1e3)
    v_grid = np.minimum(
        v_grid, np.minimum(np.r_[v_grid[1:], v_grid[-1]], np.r_[v_grid[0], v_grid[:-1]])
    )

    def v_limits(s):
        i = min(int(np.searchsorted(grid, s - 1e-12)), len(grid) - 1)
        top = np.concatenate([lim.max_velocity_rad_s, [v_grid[i]]])
        return np.column_stack([-top, top])

    acc = np.concatenate([lim.max_acceleration_rad_s2 * TOPP_ACCELERATION_SHARE, [1e9]])
    constraints = [
        toppra.constraint.JointVelocityConstraintVarying(v_limits),
        toppra.constraint.JointAccelerationConstraint(np.column_stack([-acc, acc])),
    ]
    if lim.torque is not None:
        constraints.append(_torque_constraint(toppra, lim.torque, TOPP_ACCELERATION_SHARE))
    inst = toppra.algorithm.TOPPRA(
        constraints,
        _Augmented(),
        gridpoints=grid,
        solver_wrapper="seidel",
    )
    try:
        sdd, sd = inst.compute_parameterization(0.0, 0.0)[:2]
    except Exception:
        return None
    if sd is None or sdd is None or not np.all(np.isfinite(sd)):
        return None
    return ToppLaw(grid, np.asarray(sd, float), np.asarray(sdd, float))


def _torque_constraint(toppra, torque, share: float):
    """The path torque bound as a toppra second-order constraint on (u, x) = (s̈, ṡ²).

    lower ≤ a·u + b·x ≤ upper (:class:`robots.model.dynamic_limits.PathTorque`, the bounds
    × ``share``) in toppra's canonical form a'·u + b'·x + c' = v, |v| ≤ 1, with
    a' = a/h, b' = b/h, c' = −m/h (m, h the bounds' mid-point and half-width), evaluated at
    the grid points (collocation).
    """

    class _PathTorqueConstraint(toppra.constraint.LinearConstraint):
        def __init__(self):
            super().__init__()
            self.identical = True

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            a, b, lower, upper = torque.at(gridpoints)
            mid = 0.5 * share * (upper + lower)
            half = 0.5 * share * (upper - lower)
            n = a.shape[1]
            f = np.vstack([np.eye(n), -np.eye(n)])
            return a / half, b / half, -mid / half, f, np.ones(2 * n), None, None

    return _PathTorqueConstraint()


def limit_candidates(
    d1,
    d2,
    d3,
    v_path: float,
    lim: MoveLimits,
    safe: tuple,
    topp: ToppLaw | None,
    a: float,
    b: float,
    torque_rows: tuple | None = None,
) -> list[tuple]:
    """Proposed section limits (V, A_up, A_down, J) from the TOPP-RA law on [a, b].

    V: TOPP-RA's top speed in the section (at least the sound V, at most 0.999 of the
    cruise bound |q1| V ≤ v_max, |q2| V² ≤ a_max, |q3| V³ ≤ j_max, and the TCP limit);
    A_up, A_down: its largest path acceleration and deceleration there; J: the jerk room
    left at speed V, min (j_max − |q3| V³)/|q1|; each at least the sound value, combined
    with the fractions _FRACTIONS_V × _FRACTIONS_A.
    """
    if topp is None:
        return []
    v0, a0, _, j0 = safe
    m1, m2, m3 = (np.abs(d) * DERIVATIVE_MARGIN for d in (d1, d2, d3))
    moving = m1 > 1e-9
    with np.errstate(divide="ignore"):
        v_cruise = min(
            float(
                np.min(np.where(moving, lim.max_velocity_rad_s / np.where(moving, m1, 1.0), np.inf))
            ),
            float(np.min(np.sqrt(lim.max_acceleration_rad_s2 / np.where(m2 > 0, m2, 1e-300)))),
            float(np.min(np.cbrt(lim.max_jerk_rad_s3 / np.where(m3 > 0, m3, 1e-300)))),
        )
    if torque_rows is not None:  # |b| V² within the torque room (|a|, |b|, room at d's samples)
        t_b = torque_rows[1] * DERIVATIVE_MARGIN
        room = torque_rows[2] * TORQUE_CHECK_SHARE
        with np.errstate(divide="ignore"):
            v_cruise = min(v_cruise, float(np.min(np.sqrt(room / np.where(t_b > 0, t_b, 1e-300)))))
    sd_top, up, down = topp.over(a, b)
    v1 = min(max(sd_top, v0), 0.999 * v_cruise, 1e3)
    j_room = (lim.max_jerk_rad_s3 - m3 * v1**3) / np.where(moving, m1, 1.0)
    j1 = min(float(np.min(np.where(moving, j_room, np.inf))), 1e4)
    out = []
    for fv in _FRACTIONS_V:
        for fa in _FRACTIONS_A:
            cand = (
                min(max(fv * v1, v0), v_path),
                max(fa * up, a0),
                max(fa * down, a0),
                max(j1, j0),
            )
            if cand not in out:
                out.append(cand)
    return out


def stretched_ladder(
    candidates,
    safe,
    length: float,
    s0: float,
    derivs,
    maxima,
    lim: MoveLimits,
    k: int,
    label: str,
    memo: bytes | None = None,
) -> list[tuple]:
    """Section limits to try in turn: each candidate made to hold from rest to rest.

    Each candidate's rest-to-rest profile over the section is checked
    (:func:`profile_stretch`); one that needs a stretch c > 1 is replaced by its limits
    stretched in time, (V/c, A/c², J/c³) with c +0.2 %, whose rest-to-rest profile is the
    same profile slowed down and holds exactly. Sorted by their rest-to-rest time (those
    not faster than the sound limits dropped), then the sound limits ``safe`` (V capped by
    the TCP limit) last. The choice depends continuously on the speed data, except where a
    section's profile between moving boundaries fails its check and steps down.
    ``memo``: the path's :func:`robots.motion.section.path_key` (checks made before are
    reused).
    """
    t_safe = float(section_profile(safe, 0.0, 0.0, length, k, label).duration)
    rungs = []
    for cand in candidates:
        traj = section_profile(cand, 0.0, 0.0, length, k, label)
        c = profile_stretch(traj, s0, derivs, maxima, cand, lim, memo)
        if not math.isfinite(c):
            continue
        if c > 1.0:
            c *= 1.002
            v, a_up, a_down, j = cand
            cand = (v / c, a_up / c**2, a_down / c**2, j / c**3)
            t = float(traj.duration) * c
        else:
            t = float(traj.duration)
        if cand[0] > safe[0] * (1.0 + 1e-9) or t < t_safe:
            rungs.append((t, len(rungs), cand))
    rungs.sort()
    return [(r[0], r[2]) for r in rungs] + [(t_safe, safe)]


def line_time_bound_s(
    kin,
    max_velocity_rad_s: np.ndarray,
    max_acceleration_rad_s2: np.ndarray,
    q_start: np.ndarray,
    target_pose: np.ndarray,
    tool: np.ndarray,
    v_tcp_m_s: float,
    v_ori_rad_s: float,
    robot=None,
    acc_share: float = 1.0,
) -> float:
    """Shortest duration of a MoveL from rest to rest without a jerk limit [s]: a bound.

    TOPP-RA (2000 grid points) on the line's joint path from ``q_start`` (flange pose ·
    ``tool``) to ``target_pose`` (base → TCP), under the joint velocity and acceleration
    limits, the TCP/orientation speed limit at mid-line and, given ``robot``, its joint torque
    bound along the path (:class:`robots.model.dynamic_limits.PathTorque` with Acc/100 =
    ``acc_share``, the whole bound); a jerk-limited plan of the same move under the same
    limits cannot be faster (up to TOPP-RA's discretisation). For benchmarks and tests.
    """
    path, s, q = _straight_line(kin, q_start, target_pose, tool, v_tcp_m_s, v_ori_rad_s)
    return _bound_on_line(path, s, q, max_velocity_rad_s, max_acceleration_rad_s2, robot, acc_share)


def _straight_line(kin, q_start, target_pose, tool, v_tcp_m_s: float, v_ori_rad_s: float):
    """The MoveL from rest at ``q_start`` to ``target_pose``: its LinearPath, the IK knots s
    [m] and the joint path q(s) at them [rad] (shape (len(s), dof))."""
    from robots.model.kinematics import forward_flange, ik_path

    start = forward_flange(kin, q_start) @ tool
    path = LinearPath(
        np.array([start[:3, 3], target_pose[:3, 3]]),
        np.array([start[:3, :3], target_pose[:3, :3]]),
        np.array([]),
        np.array([v_tcp_m_s]),
        np.array([v_ori_rad_s]),
    )
    s = path.knots()
    return path, s, ik_path(kin, path.poses(s) @ np.linalg.inv(tool), q_start)


def _bound_on_line(
    path, s, q, max_velocity_rad_s, max_acceleration_rad_s2, robot, acc_share
) -> float:
    """:func:`line_time_bound_s` on a joint path already solved (:func:`_straight_line`)."""
    import toppra  # here: the import costs ~0.3 s, and only linear moves need it
    from scipy.interpolate import make_interp_spline

    spl = make_interp_spline(s, q, k=5)
    v_s = float(path.speed_limit(np.array([0.5 * path.length]))[0])
    dof = q.shape[1] + 1

    class _Augmented(toppra.interpolator.AbstractGeometricPath):
        # q(s) and the path parameter itself, whose velocity limit is the TCP speed limit
        def __call__(self, ss, order=0):
            ss = np.atleast_1d(ss)
            extra = ss if order == 0 else (np.ones_like(ss) if order == 1 else 0 * ss)
            return np.column_stack([spl.derivative(order)(ss) if order else spl(ss), extra])

        @property
        def dof(self):
            return dof

        @property
        def path_interval(self):
            return np.array([0.0, path.length])

    v = np.concatenate([max_velocity_rad_s, [v_s]])
    a = np.concatenate([max_acceleration_rad_s2, [1e9]])
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.column_stack([-v, v])),
        toppra.constraint.JointAccelerationConstraint(np.column_stack([-a, a])),
    ]
    grid = np.linspace(0.0, path.length, 2001)
    if robot is not None:
        torque = PathTorque.of_path(
            robot,
            grid,
            spl(grid),
            spl.derivative(1)(grid),
            spl.derivative(2)(grid),
            max_velocity_rad_s,
            acc_share,
        )
        constraints.append(_torque_constraint(toppra, torque, 1.0))
    inst = toppra.algorithm.TOPPRA(
        constraints,
        _Augmented(),
        gridpoints=grid,
        parametrizer="ParametrizeConstAccel",
    )
    return float(inst.compute_trajectory(0.0, 0.0).duration)


def torque_line_time_bound_s(
    kin,
    robot,
    q_start: np.ndarray,
    target_pose: np.ndarray,
    tool: np.ndarray,
    v_tcp_m_s: float,
    v_ori_rad_s: float,
    settings=None,
) -> float:
    """:func:`line_time_bound_s` under the limits the planner gives the MoveL: joint speeds ×
    Override, the single-axis accelerations of :meth:`MoveLimits.linear` on the line's
    configurations, and the joint torque bound along the path (× Acc) [s]. For benchmarks and
    tests: the torque-limited time-optimal duration without a jerk limit."""
    from robots.motion.settings import MotionSettings

    ms = MotionSettings() if settings is None else settings
    path, s, q = _straight_line(kin, q_start, target_pose, tool, v_tcp_m_s, v_ori_rad_s)
    lim = MoveLimits.linear(robot, ms, q[np.linspace(0, len(q) - 1, 12).astype(int)])
    return _bound_on_line(
        path,
        s,
        q,
        lim.max_velocity_rad_s,
        lim.max_acceleration_rad_s2,
        robot,
        ms.acc_percent / 100.0,
    )
