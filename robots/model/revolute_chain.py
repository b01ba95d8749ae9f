"""A chain of revolute joints prepared for many samples at once, and its forward recursion.

Each joint k gets an *aligned* frame, its Pinocchio frame turned by a constant rotation U_k
that takes z to the joint's axis e_k (U_k·ẑ = e_k), so the joint turns its frame about z: the
placement of frame k in its parent p is E_k = C_k·Rot(ẑ, q_k), C_k = U_pᵀ·R_k⁰·U_k, with
origin t_k = U_pᵀ·t_k⁰. With every vector in the aligned frame of its own joint, the forward
recursion from the base (ω_0 = α_0 = 0, a_0 the base's acceleration) is

    b_k = a_p + α_p × t_k + ω_p × (ω_p × t_k)
    ω_k = E_kᵀ·ω_p + ẑ·q̇_k
    α_k = E_kᵀ·α_p + ẑ·q̈_k + (E_kᵀ·ω_p) × ẑ·q̇_k
    a_k = E_kᵀ·b_k                                       (the origin's acceleration)

(:func:`joint_motion`). Every vector is stored as its three components, arrays over the
samples, so every sample goes through each joint at once; the constant maps (C_k, [t_k]×)
skip their zero entries, and a URDF's placements are mostly signed permutations, so they
cost little more than a relabelling. :mod:`robots.model.chain_kinematics` (the motion of a
point) and :mod:`robots.model.chain_dynamics` (the RNEA, with a_0 = −g) build on it.

Only chains whose joints are 1-DoF revolute (Pinocchio's RX, RY, RZ and RevoluteUnaligned,
nq = nv) are covered; :func:`supports` says whether a model is one. Other models (a prismatic
track, a continuous joint stored as cos/sin) go through Pinocchio sample by sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from robots.memo import Memo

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
        aligning_rotation: U_k, the aligned frame's axes in Pinocchio's joint frame.
    """

    parent: int
    q_index: int
    to_parent: ConstantMap
    from_parent: ConstantMap
    origin_m: np.ndarray
    origin_cross: ConstantMap
    aligning_rotation: np.ndarray


@dataclass(frozen=True)
class RevoluteChain:
    """A Pinocchio model of 1-DoF revolute joints prepared for :func:`joint_motion` and
    :func:`robots.model.chain_dynamics.chain_rnea`; the bodies' data stacked over the joints
    (index k of :attr:`joints`), in aligned frames.

    Attributes:
        joints: in Pinocchio's order (a parent before its children).
        gravity_m_s2: g in the base frame, Pinocchio's ``model.gravity`` [m/s²]. Shape (3,).
        nq: number of joint coordinates.
        mass_kg: m_k [kg]. Shape (n_joints,).
        first_moment_kgm: m_k·c_k, c_k the centre of mass [kg·m]. Shape (n_joints, 3).
        first_moment_cross: [m_k·c_k]× [kg·m]. Shape (n_joints, 3, 3).
        inertia_origin_kgm2: I_k + m_k·[c_k]×·[c_k]×ᵀ, the inertia about the joint's
            origin [kg·m²]. Shape (n_joints, 3, 3).
        armature_kgm2: Pinocchio's ``model.armature`` [kg·m²]. Shape (n_joints,).
    """

    joints: tuple[ChainJoint, ...]
    gravity_m_s2: np.ndarray
    nq: int
    mass_kg: np.ndarray
    first_moment_kgm: np.ndarray
    first_moment_cross: np.ndarray
    inertia_origin_kgm2: np.ndarray
    armature_kgm2: np.ndarray

    @classmethod
    def of(cls, model: pin.Model) -> RevoluteChain:
        """Prepare ``model``, for which :func:`supports` holds."""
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
                    aligning_rotation=u,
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
            gravity_m_s2=np.array(model.gravity.linear, dtype=float),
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
    """``model`` prepared (:meth:`RevoluteChain.of`, kept for the process), or None where
    :func:`supports` does not hold."""
    held, chain = _CHAINS.get(
        id(model), lambda: (model, RevoluteChain.of(model) if supports(model) else None)
    )
    if held is not model:  # unreachable while the entry holds its model; never a wrong chain
        return RevoluteChain.of(model) if supports(model) else None
    return chain


def cross(a, b):
    """a × b for vectors whose components run along axis 0 (or 1 for a stack of them); a
    component may be a number."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def unrotate_z(s, c, v) -> Vector:
    """Rot(ẑ, q)ᵀ·v, s = sin q, c = cos q (or the columns of M·Rot(ẑ, q) from M's)."""
    return (c * v[0] + s * v[1], c * v[1] - s * v[0], v[2])


def joint_motion(chain: RevoluteChain, sin, cos, qd, qdd, base_acceleration_m_s2):
    """ω_k, α_k and a_k of every joint in its aligned frame [rad/s, rad/s², m/s²] (the module
    docstring's forward recursion).

    Args:
        chain: the prepared model.
        sin, cos: sin q and cos q. Shape (nq, n_samples).
        qd, qdd: joint velocities [rad/s] and accelerations [rad/s²]. Shape (nq, n_samples).
        base_acceleration_m_s2: a_0 in the base frame (−g for the RNEA) [m/s²]. Shape (3,).

    Returns:
        (omega, alpha, acc), each shape (n_joints, 3, n_samples).
    """
    nj, n = len(chain.joints), qd.shape[1]
    omega, alpha, acc = (np.empty((nj, 3, n)) for _ in range(3))
    for k, joint in enumerate(chain.joints):
        i = joint.q_index
        s, c = sin[i], cos[i]
        v, dv = qd[i], qdd[i]
        if joint.parent < 0:
            u = joint.from_parent.matrix @ np.asarray(base_acceleration_m_s2, dtype=float)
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
            out[0], out[1], out[2] = unrotate_z(s, c, joint.from_parent(vec))
        # ω_k = ω' + ẑ·q̇; α_k = α' + ẑ·q̈ + ω' × ẑ·q̇, ω' × ẑ = (ω'_y, −ω'_x, 0)
        alpha[k, 0] += v * omega[k, 1]
        alpha[k, 1] -= v * omega[k, 0]
        alpha[k, 2] += dv
        omega[k, 2] += v
    return omega, alpha, acc
