"""Inverse dynamics of a chain of revolute joints for many samples at once: the recursive
Newton–Euler algorithm (RNEA) on arrays, τ = A(q)·q̈ + J(q, q̇) + Q(q) (2.1).

In the aligned frames of :mod:`robots.model.revolute_chain` (E_k, t_k, ẑ the joint axis), after
its forward recursion with a_0 = −g (gravity as an upward acceleration of the base):

    body k (mass m_k, centre of mass c_k, h_k = m_k·c_k, inertia I_O,k about the origin)
        F_k = m_k·a_k + α_k × h_k + ω_k × (ω_k × h_k)
        N_k = I_O,k·α_k + ω_k × (I_O,k·ω_k) + h_k × a_k     (moment about the origin)
    backward, tip to base
        f_k = F_k + Σ_children E_j·f_j
        n_k = N_k + Σ_children (E_j·n_j + t_j × E_j·f_j)
        τ_k = ẑ·n_k + armature_k·q̈_k

the same torques as Pinocchio's ``rnea`` (which also adds ``model.armature``·q̈): every
sample goes through each joint at once, and the bodies' terms through all joints at once. On
2000 samples of the IRB 6640 this takes about half of Pinocchio's per-sample loop
(scripts/bench_energy.py measures it).
"""

from __future__ import annotations

import numpy as np

from robots.model.revolute_chain import RevoluteChain, cross, joint_motion


def chain_rnea(chain: RevoluteChain, q, qd, qdd) -> np.ndarray:
    """τ = RNEA(q, q̇, q̈) for every sample [N·m] (the module docstring's recursion).

    Args:
        chain: the prepared model (:func:`robots.model.revolute_chain.revolute_chain`).
        q, qd, qdd: joint positions [rad], velocities [rad/s], accelerations [rad/s²].
            Shape (n_samples, nq).

    Returns:
        Shape (n_samples, nq).
    """
    q, qd, qdd = (np.ascontiguousarray(np.asarray(a, dtype=float).T) for a in (q, qd, qdd))
    sin, cos = np.sin(q), np.cos(q)
    omega, alpha, acc = joint_motion(chain, sin, cos, qd, qdd, -chain.gravity_m_s2)
    # every body at once: F = m·a + α × h + ω × (ω × h), N = I_O·α + ω × (I_O·ω) + h × a,
    # h = m·c (the module docstring's F_k and N_k, moved to the origin)
    h = chain.first_moment_kgm[:, :, None]
    h_x = chain.first_moment_cross
    w_h = np.sum(h * omega, axis=1)
    w_w = np.sum(omega * omega, axis=1)
    force = (
        chain.mass_kg[:, None, None] * acc
        - np.matmul(h_x, alpha)
        + omega * w_h[:, None, :]
        - h * w_w[:, None, :]
    )
    i_o = chain.inertia_origin_kgm2
    i_w = np.matmul(i_o, omega)
    moment = np.matmul(i_o, alpha) + np.matmul(h_x, acc)
    moment += np.stack(cross(omega.transpose(1, 0, 2), i_w.transpose(1, 0, 2)), axis=1)
    tau = np.empty(q.shape[::-1])  # (n_samples, nq), rows contiguous as the callers expect
    for k in range(len(chain.joints) - 1, -1, -1):
        joint = chain.joints[k]
        i = joint.q_index
        tau[:, i] = moment[k, 2]
        p = joint.parent
        if p < 0:
            continue
        s, c = sin[i], cos[i]
        f_k, n_k = force[k], moment[k]
        # E_k·v = C_k·Rot(ẑ, q)·v
        f_up = joint.to_parent((c * f_k[0] - s * f_k[1], s * f_k[0] + c * f_k[1], f_k[2]))
        n_up = joint.to_parent((c * n_k[0] - s * n_k[1], s * n_k[0] + c * n_k[1], n_k[2]))
        t_f = joint.origin_cross(f_up)
        for j in range(3):
            force[p, j] += f_up[j]
            moment[p, j] += n_up[j] + t_f[j]
    tau += qdd.T * chain.armature_kgm2
    return tau
