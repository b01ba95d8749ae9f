"""Position, velocity and acceleration of a point on a frame, for many joint states at once.

The forward recursion of a serial chain of revolute joints, on arrays of samples: for joint k
with parent p, placement (R_k⁰, t_k) in its parent and unit axis e_k in its own frame,

    R_k = R_p·R_k⁰·Rot(e_k, q_k),     p_k = p_p + R_p·t_k,     z_k = R_k·e_k,
    ω_k = ω_p + z_k·q̇_k,              v_k = v_p + ω_p × r,      r = p_k − p_p,
    α_k = α_p + z_k·q̈_k + ω_p × z_k·q̇_k,
    a_k = a_p + α_p × r + ω_p × (ω_p × r),

and a point c fixed on a frame of joint k: p = p_k + R_k·c, v = v_k + ω_k × R_k·c, a = a_k +
α_k × R_k·c + ω_k × (ω_k × R_k·c) (the classical acceleration). These are the same quantities
as Pinocchio's ``forwardKinematics`` and ``getFrameVelocity``/``getFrameClassicalAcceleration``
in LOCAL_WORLD_ALIGNED, one sample at a time (tests/robots/model/test_chain_kinematics.py
shows them equal to round-off); here every sample goes through each joint at once, which on
a 2000-sample move of the IRB 6640 takes about a quarter of that per-sample loop's time
(5.6 against 22 ms).

Only chains whose joints are 1-DoF revolute (Pinocchio's RX, RY, RZ and RevoluteUnaligned,
nq = nv) are covered; :func:`supports` says whether a model is one. Other models (a prismatic
track, a continuous joint stored as cos/sin) go through Pinocchio sample by sample.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

_AXES = {
    "JointModelRX": (1.0, 0.0, 0.0),
    "JointModelRY": (0.0, 1.0, 0.0),
    "JointModelRZ": (0.0, 0.0, 1.0),
}


def revolute_axis(joint) -> np.ndarray | None:
    """The joint's unit axis in its own frame, or None for a joint this module does not cover."""
    name = joint.shortname()
    if name in _AXES:
        return np.array(_AXES[name])
    if name == "JointModelRevoluteUnaligned":
        axis = np.array(joint.extract().axis, dtype=float)
        return axis / np.linalg.norm(axis)
    return None


def supports(model: pin.Model) -> bool:
    """True where every joint of ``model`` is a 1-DoF revolute joint (nq = nv)."""
    return model.nq == model.nv and all(
        revolute_axis(model.joints[k]) is not None for k in range(1, model.njoints)
    )


def _skew(axis: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b for vectors stored as rows of components, shape (3, n)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def point_kinematics(
    model: pin.Model, frame_id: int, q, qd, qdd, offset_m
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Base-frame position [m], velocity [m/s] and acceleration [m/s²] of the point
    ``offset_m`` (in frame ``frame_id``'s axes, from its origin) for every sample.

    Args:
        model: a Pinocchio model for which :func:`supports` holds.
        frame_id: the frame the point is fixed on.
        q, qd, qdd: joint positions [rad], velocities [rad/s], accelerations [rad/s²].
            Shape (n_samples, nq).
        offset_m: the point in the frame [m]. Shape (3,) or (n_samples, 3).

    Returns:
        (position, velocity, acceleration), each (n_samples, 3).
    """
    q, qd, qdd = (np.asarray(a, dtype=float).T for a in (q, qd, qdd))  # (nq, n)
    n = q.shape[1]
    # every vector as (3, n) and every rotation as (3, 3, n): the products run over samples
    rot = np.repeat(np.eye(3)[:, :, None], n, axis=2)
    pos, vel, acc, omega, alpha = (np.zeros((3, n)) for _ in range(5))
    frame = model.frames[frame_id]
    chain = []
    k = int(frame.parentJoint)
    while k > 0:
        chain.append(k)
        k = int(model.parents[k])
    for k in reversed(chain):
        joint = model.joints[k]
        axis = revolute_axis(joint)
        i = joint.idx_q
        place = model.jointPlacements[k]
        r = np.einsum("ijn,j->in", rot, place.translation)
        # R_k = M·Rot(e, q) = M + sin q·M·K + (1 − cos q)·M·K², M = R_p·R⁰, K = [e]×
        m = np.einsum("ijn,jk->ikn", rot, place.rotation)
        kk = _skew(axis)
        rot = (
            m
            + np.sin(q[i]) * np.einsum("ijn,jk->ikn", m, kk)
            + (1.0 - np.cos(q[i])) * np.einsum("ijn,jk->ikn", m, kk @ kk)
        )
        z = np.einsum("ijn,j->in", m, axis)  # Rot(e, q) leaves e as it is
        zqd = z * qd[i]
        pos = pos + r
        acc = acc + _cross(alpha, r) + _cross(omega, _cross(omega, r))
        vel = vel + _cross(omega, r)
        alpha = alpha + z * qdd[i] + _cross(omega, zqd)
        omega = omega + zqd
    offset = np.broadcast_to(np.asarray(offset_m, dtype=float), (n, 3))
    local = (frame.placement.translation + offset @ frame.placement.rotation.T).T
    c = np.einsum("ijn,jn->in", rot, local)
    w_c = _cross(omega, c)
    return (
        (pos + c).T,
        (vel + w_c).T,
        (acc + _cross(alpha, c) + _cross(omega, w_c)).T,
    )
