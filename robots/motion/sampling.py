"""Sampling a timeline: joint states, joint jerk and exact TCP kinematics at a fixed rate."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from robots.errors import MotionError
from robots.model.chain_kinematics import point_kinematics
from robots.model.kinematics import (
    ArmKinematics,
)
from robots.model.revolute_chain import supports
from robots.motion.timeline import Timeline
from robots.motion.trajectory import PlannedInstruction, Trajectory


def n_samples(total_s: float, rate_hz: float) -> int:
    """Samples of a timeline of ``total_s`` [s] at ``rate_hz`` [Hz]: the last sample at or just
    past the end (the duration rounds up to whole samples), at least two."""
    return max(int(math.ceil(total_s * rate_hz - 1e-9)) + 1, 2)


def sampled_duration_s(total_s: float, rate_hz: float) -> float:
    """The duration of :func:`sample_timeline`'s trajectory [s], without sampling it (the
    same double: its last sample time minus its first)."""
    return float((n_samples(total_s, rate_hz) - 1) * (1.0 / rate_hz))


def joint_states_at(tl: Timeline, t: np.ndarray, end_state) -> tuple[np.ndarray, ...]:
    """Joint positions [rad], velocities, accelerations and jerks at the times ``t`` [s] of
    the timeline, and the timeline entry each time belongs to (after the last piece: at rest
    at ``end_state``).

    Each time is evaluated on its own, so the states at a few of :func:`sample_timeline`'s
    sample times are the doubles it gives there.

    Returns:
        (q, qd, qdd, qddd), each shape (len(t), n_joints), and the owners, shape (len(t),).
    """
    n, dof = len(t), len(end_state.position_rad)
    q = np.empty((n, dof))
    qd = np.zeros((n, dof))
    qdd = np.zeros((n, dof))
    qddd = np.zeros((n, dof))
    owner = np.zeros(n, int)
    filled = np.zeros(n, bool)
    for k, (t0, piece, owners) in enumerate(tl.pieces):
        t1 = tl.pieces[k + 1][0] if k + 1 < len(tl.pieces) else math.inf
        m = (t >= t0 - 1e-12) & (t < t1 - 1e-12) & ~filled
        if not np.any(m):
            continue
        tloc = np.minimum(t[m] - t0, piece.duration_s)
        a, b, c, d = piece.evaluate(tloc)
        q[m], qd[m], qdd[m], qddd[m] = a, b, c, d
        starts = np.array([o[0] for o in owners])
        pos = np.searchsorted(starts, tloc, side="right") - 1
        owner[m] = np.array([o[1] for o in owners])[np.clip(pos, 0, len(owners) - 1)]
        beyond = t[m] - t0 > piece.duration_s + 1e-12
        if np.any(beyond):  # past the end of the last piece: at rest at the final state
            mm = np.flatnonzero(m)[beyond]
            q[mm] = end_state.position_rad
            qd[mm] = qdd[mm] = qddd[mm] = 0.0
        filled |= m
    if not np.all(filled):
        q[~filled] = end_state.position_rad
    return q, qd, qdd, qddd, owner


#: The most samples a sampled trajectory may have. Estimated from memory: each sample holds
#: about 40 doubles (q, q̇, q̈, q⃛, TCP position to jerk, owner), 320 B, so 10⁷ samples are
#: ~3 GB before the energy chain copies any of it; at the default 1 kHz that is 2.8 h of
#: motion, ~170 cycles of Station A. A longer plan comes from slow speed data over long paths
#: (``v1`` over metres) or many long waits, and is refused at the instruction that crosses it.
MAX_SAMPLES = 10_000_000


def check_length(tl: Timeline, rate_hz: float) -> None:
    """Refuse a timeline whose sampling would exceed :data:`MAX_SAMPLES`, naming the
    instruction (line, name) during which the bound is crossed.

    Raises:
        MotionError: the trajectory would be too long.
    """
    if n_samples(tl.t, rate_hz) <= MAX_SAMPLES:
        return
    t_max = (MAX_SAMPLES - 1) / rate_hz
    k = max(int(np.searchsorted(np.asarray(tl.entry_starts), t_max, side="right")) - 1, 0)
    where = ""
    if tl.entries:
        e = tl.entries[k]
        where = f"{e.source if e.source is not None else f'line {e.line}'}: {e.name}: "
    raise MotionError(
        f"{where}the trajectory reaches {tl.t:.6g} s, {n_samples(tl.t, rate_hz)} samples at "
        f"{rate_hz:g} Hz; at most {MAX_SAMPLES} samples ({t_max:.6g} s) are planned"
    )


def sample_timeline(
    kin: ArmKinematics, robot, tl: Timeline, rate_hz: float, end_state, tcp: bool = True
) -> Trajectory:
    """The timeline sampled at ``rate_hz``; ``tcp=False``: the joints only (the trajectory's
    TCP arrays None), for a run that needs no TCP quantity (``robots.energy.run.dc_side_run``)."""
    check_length(tl, rate_hz)
    dt = 1.0 / rate_hz
    total = tl.t
    n = n_samples(total, rate_hz)
    t = np.arange(n) * dt
    q, qd, qdd, qddd, owner = joint_states_at(tl, t, end_state)
    pos = vel = acc = jerk = None
    if tcp:
        tools = [e.tool if e.tool is not None else kin.transform_flange_to_tcp for e in tl.entries]
        if not tools:
            tools = [kin.transform_flange_to_tcp]
        offsets = np.array([t[:3, 3] for t in tools])[owner]
        pos, vel, acc = tcp_kinematics(kin.pin_model, kin.flange_frame_id, q, qd, qdd, offsets)
        jerk = np.gradient(acc, dt, axis=0) if n > 2 else np.zeros_like(acc)
    starts = tl.entry_starts + [total]
    planned = tuple(
        PlannedInstruction(
            e.index,
            e.line,
            e.name,
            float(starts[k]),
            float(starts[k + 1] - starts[k]),
            None if e.limits is None else tuple(float(v) for v in e.limits.max_acceleration_rad_s2),
            None if e.limits is None else tuple(float(v) for v in e.limits.max_jerk_rad_s3),
        )
        for k, e in enumerate(tl.entries)
    )
    return Trajectory(t, q, qd, qdd, qddd, pos, vel, acc, jerk, owner, planned)


def tcp_kinematics(
    pin_model, flange_frame_id: int, q, qd, qdd, tool_offset_m
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """TCP position, velocity and acceleration in the base frame (exact).

    The TCP is the point t_tool of the flange body: v = v_f + ω×r, a = a_f + α×r + ω×(ω×r),
    r = R·t_tool. For a chain of revolute joints every sample goes through the joints at once
    (:func:`robots.model.chain_kinematics.point_kinematics`); another model goes through
    Pinocchio sample by sample (the flange's placement, spatial velocity and classical
    acceleration in LOCAL_WORLD_ALIGNED). Both give the same numbers to round-off.

    Args:
        pin_model: the Pinocchio model; ``flange_frame_id`` its flange frame.
        q, qd, qdd: joint positions [rad], velocities [rad/s], accelerations [rad/s²].
            Shape (n_samples, n_joints).
        tool_offset_m: t_tool, the TCP in the flange frame [m]. Shape (n_samples, 3) or (3,).

    Returns:
        (position [m], velocity [m/s], acceleration [m/s²]), each (n_samples, 3).
    """
    if supports(pin_model):
        return point_kinematics(pin_model, flange_frame_id, q, qd, qdd, tool_offset_m)
    return _tcp_kinematics_per_sample(pin_model, flange_frame_id, q, qd, qdd, tool_offset_m)


def _tcp_kinematics_per_sample(pin_model, flange_frame_id: int, q, qd, qdd, tool_offset_m):
    """:func:`tcp_kinematics` through Pinocchio, one sample at a time."""
    model = pin_model
    data = model.createData()
    fid = flange_frame_id
    n = q.shape[0]
    p_f = np.empty((n, 3))
    rot = np.empty((n, 3, 3))
    v_f = np.empty((n, 6))
    a_f = np.empty((n, 6))
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for i in range(n):
        pin.forwardKinematics(model, data, q[i], qd[i], qdd[i])
        om = pin.updateFramePlacement(model, data, fid)
        p_f[i] = om.translation
        rot[i] = om.rotation
        v_f[i] = pin.getFrameVelocity(model, data, fid, lwa).vector
        a_f[i] = pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector
    offs = np.broadcast_to(np.asarray(tool_offset_m, float), (n, 3))
    r = np.einsum("nij,nj->ni", rot, offs)
    w, alpha = v_f[:, 3:], a_f[:, 3:]
    pos = p_f + r
    vel = v_f[:, :3] + np.cross(w, r)
    acc = a_f[:, :3] + np.cross(alpha, r) + np.cross(w, np.cross(w, r))
    return pos, vel, acc
