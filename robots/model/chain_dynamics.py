"""Inverse dynamics of a chain of revolute joints for many samples at once: the recursive
Newton–Euler algorithm (RNEA) on arrays, τ = A(q)·q̈ + J(q, q̇) + Q(q) (2.1).

Each joint k gets an *aligned* frame, its Pinocchio frame turned by a constant rotation U_k
that takes z to the joint's axis e_k (U_k·ẑ = e_k), so the joint rotates its frame about z:
the placement of frame k in its parent p is E_k = C_k·Rot(ẑ, q_k), C_k = U_pᵀ·R_k⁰·U_k, with
origin t_k = U_pᵀ·t_k⁰. With every vector in the frame of its own body (ẑ the joint axis,
g the gravity vector, Pinocchio's ``model.gravity``):

    forward, base to tip (ω_0 = α_0 = 0, a_0 = −g: gravity as an upward acceleration)
        b_k = a_p + α_p × t_k + ω_p × (ω_p × t_k)
        ω_k = E_kᵀ·ω_p + ẑ·q̇_k
        α_k = E_kᵀ·α_p + ẑ·q̈_k + (E_kᵀ·ω_p) × ẑ·q̇_k
        a_k = E_kᵀ·b_k                                       (acceleration of the origin)
    body k (mass m_k, centre of mass c_k, inertia I_k about it)
        F_k = m_k·(a_k + α_k × c_k + ω_k × (ω_k × c_k))
        N_k = I_k·α_k + ω_k × (I_k·ω_k) + c_k × F_k          (moment about the origin)
    backward, tip to base
        f_k = F_k + Σ_children E_j·f_j
        n_k = N_k + Σ_children (E_j·n_j + t_j × E_j·f_j)
        τ_k = ẑ·n_k + armature_k·q̈_k

the same quantities as Pinocchio's ``rnea`` (which also adds ``model.armature``·q̈), but
with each vector stored as its three components, arrays over the samples, so every sample
goes through each joint at once. The constant maps (C_k, [t_k]×, [c_k]×, I_k) skip their
zero entries, and the rotations of a URDF's placements are mostly signed permutations, so
most of them cost nothing but a relabelling. On a 2000-sample move of the IRB 6640 this takes
about a quarter of Pinocchio's per-sample loop (scripts/bench_energy_run.py measures it).

Only chains whose joints are 1-DoF revolute are covered
(:func:`robots.model.chain_kinematics.supports`); others go through Pinocchio.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from robots.memo import Memo
from robots.model.chain_kinematics import revolute_axis, supports

Vector = tuple[np.ndarray, np.ndarray, np.ndarray]
"""A 3-vector per sample as its x, y and z components, each shape (n_samples,)."""


@dataclass(frozen=True)
class ConstantMap:
    """A constant 3×3 matrix applied to a :data:`Vector`, skipping its zero entries.

    Attributes:
        matrix: the matrix. Shape (3, 3).
        rows: per output component, the (input component, coefficient) pairs of its nonzero
            entries; a coefficient of ±1 is not multiplied.
    """

    matrix: np.ndarray
    rows: tuple[tuple[tuple[int, float], ...], ...]

    @classmethod
    def of(cls, matrix: np.ndarray) -> ConstantMap:
        m = np.asarray(matrix, dtype=float)
        return cls(
            m,
            tuple(tuple((j, float(m[i, j])) for j in range(3) if m[i, j] != 0.0) for i in range(3)),
        )

    def __call__(self, v) -> Vector:
        return tuple(_combine(row, v) for row in self.rows)  # type: ignore[return-value]


def _combine(row: tuple[tuple[int, float], ...], v: Vector) -> np.ndarray:
    """Σ coefficient·v[j] over the row's entries (no array is written in place, so a row
    of one unit entry returns v[j] itself)."""
    out = None
    for j, coeff in row:
        term = v[j] if coeff == 1.0 else (-v[j] if coeff == -1.0 else coeff * v[j])
        out = term if out is None else out + term
    return np.zeros_like(v[0]) if out is None else out


def _aligning_rotation(axis: np.ndarray) -> np.ndarray:
    """U with U·ẑ = ``axis``, right-handed; a permutation of the base axes for x, y and z."""
    e = np.asarray(axis, dtype=float)
    for k in range(3):
        if np.array_equal(e, np.eye(3)[k]):
            # columns: the two axes after e in cyclic order, then e (x → y, z, x; y → z, x, y)
            return np.eye(3)[:, [(k + 1) % 3, (k + 2) % 3, k]]
    helper = np.eye(3)[0] if abs(e[0]) < 0.9 else np.eye(3)[1]
    x = np.cross(helper, e)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(e, x), e])


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@dataclass(frozen=True)
class ChainJoint:
    """The sample-independent data of one joint, in aligned frames.

    Attributes:
        parent: position of the parent joint in :attr:`RevoluteChain.joints`, −1 for the base.
        q_index: the joint's index in q.
        to_parent: C_k, aligned frame k's axes in its parent's at q_k = 0.
        from_parent: C_kᵀ.
        origin_m: t_k, the joint's origin in its parent's aligned frame [m]. Shape (3,).
        origin_cross: [t_k]× (v ↦ t_k × v).
    """

    parent: int
    q_index: int
    to_parent: ConstantMap
    from_parent: ConstantMap
    origin_m: np.ndarray
    origin_cross: ConstantMap


@dataclass(frozen=True)
class RevoluteChain:
    """A Pinocchio model of 1-DoF revolute joints prepared for :func:`chain_rnea`; the bodies'
    data stacked over the joints (index k of :attr:`joints`), in aligned frames.

    Attributes:
        joints: in Pinocchio's order (a parent before its children).
        base_acceleration: −g in the base frame [m/s²]. Shape (3,).
        nq: number of joint coordinates.
        mass_kg: m_k [kg]. Shape (n_joints,).
        first_moment_kgm: m_k·c_k, c_k the centre of mass [kg·m]. Shape (n_joints, 3).
        first_moment_cross: [m_k·c_k]× [kg·m]. Shape (n_joints, 3, 3).
        inertia_origin_kgm2: I_k + m_k·[c_k]×·[c_k]×ᵀ, the inertia about the joint's
            origin [kg·m²]. Shape (n_joints, 3, 3).
        armature_kgm2: Pinocchio's ``model.armature`` [kg·m²]. Shape (n_joints,).
    """

    joints: tuple[ChainJoint, ...]
    base_acceleration: np.ndarray
    nq: int
    mass_kg: np.ndarray
    first_moment_kgm: np.ndarray
    first_moment_cross: np.ndarray
    inertia_origin_kgm2: np.ndarray
    armature_kgm2: np.ndarray

    @classmethod
    def of(cls, model: pin.Model) -> RevoluteChain:
        """Prepare ``model``, for which :func:`robots.model.chain_kinematics.supports` holds."""
        aligned = {0: np.eye(3)}
        joints, mass, moment, inertia, armature = [], [], [], [], []
        for k in range(1, model.njoints):
            joint = model.joints[k]
            u = _aligning_rotation(revolute_axis(joint))
            aligned[k] = u
            p = int(model.parents[k])
            place = model.jointPlacements[k]
            c_k = aligned[p].T @ place.rotation @ u
            t_k = aligned[p].T @ place.translation
            joints.append(
                ChainJoint(
                    parent=p - 1,
                    q_index=int(joint.idx_q),
                    to_parent=ConstantMap.of(c_k),
                    from_parent=ConstantMap.of(c_k.T),
                    origin_m=t_k,
                    origin_cross=ConstantMap.of(_skew(t_k)),
                )
            )
            body = model.inertias[k]
            com = u.T @ body.lever
            cx = _skew(com)
            mass.append(float(body.mass))
            moment.append(body.mass * com)
            inertia.append(u.T @ body.inertia @ u - body.mass * cx @ cx)
            armature.append(float(model.armature[joint.idx_v]))
        moment_arr = np.array(moment).reshape(-1, 3)
        return cls(
            joints=tuple(joints),
            base_acceleration=-np.array(model.gravity.linear, dtype=float),
            nq=int(model.nq),
            mass_kg=np.array(mass),
            first_moment_kgm=moment_arr,
            first_moment_cross=np.array([_skew(h) for h in moment_arr]).reshape(-1, 3, 3),
            inertia_origin_kgm2=np.array(inertia).reshape(-1, 3, 3),
            armature_kgm2=np.array(armature),
        )


#: prepared chains by the model object's id; an entry holds the model itself, so a hit is the
#: same model (an id is only reused after its object is gone). A robot's models are built once
#: and not changed (robots.model.robot), and a process holds a few dozen at most [1]
_CHAINS = Memo(64)


def revolute_chain(model: pin.Model) -> RevoluteChain | None:
    """``model`` prepared for :func:`chain_rnea` (kept for the process), or None where
    :func:`robots.model.chain_kinematics.supports` does not hold."""
    held, chain = _CHAINS.get(
        id(model), lambda: (model, RevoluteChain.of(model) if supports(model) else None)
    )
    if held is not model:  # unreachable while the entry holds its model; never a wrong chain
        return RevoluteChain.of(model) if supports(model) else None
    return chain


def _cross(a, b):
    """a × b for vectors whose components run along axis 0 (or 1 for a stack of them)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _forward(chain: RevoluteChain, sin, cos, qd, qdd):
    """ω_k, α_k and a_k of every joint in its aligned frame [rad/s, rad/s², m/s²]
    (the module docstring's forward pass). Each shape (n_joints, 3, n_samples)."""
    nj, n = len(chain.joints), qd.shape[1]
    omega, alpha, acc = (np.empty((nj, 3, n)) for _ in range(3))
    for k, joint in enumerate(chain.joints):
        i = joint.q_index
        s, c = sin[i], cos[i]
        v, dv = qd[i], qdd[i]
        if joint.parent < 0:
            u = joint.from_parent.matrix @ chain.base_acceleration
            omega[k, :2] = 0.0
            omega[k, 2] = v
            alpha[k, :2] = 0.0
            alpha[k, 2] = dv
            acc[k, 0] = c * u[0] + s * u[1]
            acc[k, 1] = c * u[1] - s * u[0]
            acc[k, 2] = u[2]
            continue
        p = joint.parent
        w_p, al_p = omega[p], alpha[p]
        # b = a_p + α_p × t + ω_p × (ω_p × t), ω × (ω × t) = ω·(ω·t) − t·|ω|²
        t = joint.origin_m
        t_al = joint.origin_cross(al_p)
        w_t = sum(t[j] * w_p[j] for j in range(3) if t[j] != 0.0)
        w_w = w_p[0] * w_p[0] + w_p[1] * w_p[1] + w_p[2] * w_p[2]
        b = tuple(
            acc[p, j] - t_al[j] + w_p[j] * w_t - t[j] * w_w
            if t[j] != 0.0
            else acc[p, j] - t_al[j] + w_p[j] * w_t
            for j in range(3)
        )
        # rotate into frame k: Rot(ẑ, q)ᵀ·C_kᵀ·v
        for out, vec in ((omega[k], w_p), (alpha[k], al_p), (acc[k], b)):
            x, y, z = joint.from_parent(vec)
            out[0] = c * x + s * y
            out[1] = c * y - s * x
            out[2] = z
        # ω_k = ω' + ẑ·q̇; α_k = α' + ẑ·q̈ + ω' × ẑ·q̇, ω' × ẑ = (ω'_y, −ω'_x, 0)
        alpha[k, 0] += v * omega[k, 1]
        alpha[k, 1] -= v * omega[k, 0]
        alpha[k, 2] += dv
        omega[k, 2] += v
    return omega, alpha, acc


def chain_rnea(chain: RevoluteChain, q, qd, qdd) -> np.ndarray:
    """τ = RNEA(q, q̇, q̈) for every sample [N·m] (the module docstring's recursion).

    Args:
        chain: the prepared model (:meth:`RevoluteChain.of`).
        q, qd, qdd: joint positions [rad], velocities [rad/s], accelerations [rad/s²].
            Shape (n_samples, nq).

    Returns:
        Shape (n_samples, nq).
    """
    q, qd, qdd = (np.ascontiguousarray(np.asarray(a, dtype=float).T) for a in (q, qd, qdd))
    sin, cos = np.sin(q), np.cos(q)
    omega, alpha, acc = _forward(chain, sin, cos, qd, qdd)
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
    moment += np.stack(_cross(omega.transpose(1, 0, 2), i_w.transpose(1, 0, 2)), axis=1)
    tau = np.empty_like(q)
    for k in range(len(chain.joints) - 1, -1, -1):
        joint = chain.joints[k]
        i = joint.q_index
        tau[i] = moment[k, 2]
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
    tau += chain.armature_kgm2[:, None] * qdd
    return tau.T
