"""Position, velocity and acceleration of a point on a frame, for many joint states at once.

On the forward recursion of :mod:`robots.model.revolute_chain` (ω_k, α_k and the origin's
acceleration a_k of each joint in its aligned frame, the base at rest), along the joints from
the base to the point's frame:

    R_k = R_p·C_k·Rot(ẑ, q_k),    p_k = p_p + R_p·t_k,    v_k = E_kᵀ·(v_p + ω_p × t_k)

(R_k the aligned frame's axes in the base frame, v_k its origin's velocity in its own axes),
and for a point r fixed on the frame of joint k (in its aligned axes): p = p_k + R_k·r,
v = R_k·(v_k + ω_k × r), a = R_k·(a_k + α_k × r + ω_k × (ω_k × r)) (the classical
acceleration). These are the same quantities as Pinocchio's ``forwardKinematics`` and
``getFrameVelocity``/``getFrameClassicalAcceleration`` in LOCAL_WORLD_ALIGNED, one sample at a
time (tests/robots/model/test_chain_kinematics.py shows them equal to round-off); here every
sample goes through each joint at once.

Only chains whose joints are 1-DoF revolute are covered
(:func:`robots.model.revolute_chain.supports`); other models go through Pinocchio.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from robots.model.revolute_chain import cross, joint_motion, revolute_chain, unrotate_z


def _rotate(columns, v):
    """R·v for R given by its columns (each (3, n)) and v by its components."""
    return columns[0] * v[0] + columns[1] * v[1] + columns[2] * v[2]


def point_kinematics(
    model: pin.Model, frame_id: int, q, qd, qdd, offset_m
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Base-frame position [m], velocity [m/s] and acceleration [m/s²] of the point
    ``offset_m`` (in frame ``frame_id``'s axes, from its origin) for every sample.

    Args:
        model: a Pinocchio model for which :func:`robots.model.revolute_chain.supports` holds.
        frame_id: the frame the point is fixed on.
        q, qd, qdd: joint positions [rad], velocities [rad/s], accelerations [rad/s²].
            Shape (n_samples, nq).
        offset_m: the point in the frame [m]. Shape (3,) or (n_samples, 3).

    Returns:
        (position, velocity, acceleration), each (n_samples, 3).
    """
    chain = revolute_chain(model)
    q, qd, qdd = (np.ascontiguousarray(np.asarray(a, dtype=float).T) for a in (q, qd, qdd))
    n = q.shape[1]
    sin, cos = np.sin(q), np.cos(q)
    omega, alpha, acc = joint_motion(chain, sin, cos, qd, qdd, np.zeros(3))
    frame = model.frames[frame_id]
    path = []
    k = int(frame.parentJoint) - 1
    while k >= 0:
        path.append(k)
        k = chain.joints[k].parent
    columns = tuple(np.repeat(np.eye(3)[:, j : j + 1], n, axis=1) for j in range(3))
    pos = np.zeros((3, n))
    vel = (np.zeros(n),) * 3
    for k in reversed(path):
        joint = chain.joints[k]
        i = joint.q_index
        t = joint.origin_m
        pos = pos + sum(t[j] * columns[j] for j in range(3) if t[j] != 0.0)
        if joint.parent >= 0:
            t_w = joint.origin_cross(omega[joint.parent])  # t × ω_p = −ω_p × t
            v_in = tuple(vel[j] - t_w[j] for j in range(3))
            vel = unrotate_z(sin[i], cos[i], joint.from_parent(v_in))
        # the columns of R_p·C_k are C_kᵀ applied to R_p's, then Rot(ẑ, q) combines them
        columns = unrotate_z(sin[i], cos[i], joint.from_parent(columns))
    k = path[0] if path else None
    u = chain.joints[k].aligning_rotation if path else np.eye(3)
    offset = np.asarray(offset_m, dtype=float)
    local = frame.placement.translation + offset @ frame.placement.rotation.T
    r = local @ u  # Uᵀ·local, in the aligned axes
    r = tuple(r[..., j] for j in range(3))  # numbers, or arrays over the samples
    if k is None:  # a frame on the base
        zero = np.zeros((3, n))
        return (pos + _rotate(columns, r)).T, zero.T, zero.copy().T
    w, al, a = omega[k], alpha[k], acc[k]
    w_r = cross(w, r)
    v_point = tuple(vel[j] + w_r[j] for j in range(3))
    al_r, w_w_r = cross(al, r), cross(w, w_r)
    a_point = tuple(a[j] + al_r[j] + w_w_r[j] for j in range(3))
    return (
        (pos + _rotate(columns, r)).T,
        _rotate(columns, v_point).T,
        _rotate(columns, a_point).T,
    )
