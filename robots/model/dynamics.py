"""Nominal inverse dynamics along a trajectory: the torques of the `simulated` data set.

The rigid bodies follow (2.1), τ = A(q)·q̈ + J(q, q̇) + Q(q), evaluated with the recursive
Newton–Euler algorithm (:mod:`robots.model.chain_dynamics`, or Pinocchio's) on the robot's
nominal model (links and the tool as payload). The motor must also carry the
gear friction and the reducer's load-dependent loss and accelerate its rotor, and it is
helped by the axis-2 balancer, so the torque it delivers at the joint is

    τ_joint = τ_load + τ_f(q̇, T) + μ·|τ_load|·sign(q̇) + N²·J_m·q̈,
    τ_load = RNEA(q, q̇, q̈) − τ_bal(q).

This module is also where the robot's mechanical energy (kinetic + potential, rotors and
balancer spring included) is computed, independently of the torques, for energy balances.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from robots.chain.drive import gear_loss_torque_nm, joint_friction_torque_nm
from robots.errors import MotionError
from robots.model.chain_dynamics import chain_rnea
from robots.model.revolute_chain import revolute_chain


@dataclass(frozen=True)
class JointTorques:
    """The torque a motor delivers at its joint, split by cause. Shape (n_samples, n_joints).

    Attributes:
        rigid_body_nm: RNEA torque of links and payload minus the balancer's help, the load
            the gear transmits τ_load [N·m].
        friction_nm: gear friction τ_f(q̇, T) [N·m].
        rotor_inertia_nm: reflected rotor inertia N²·J_m·q̈ [N·m].
        friction_power_w: τ_f·q̇ ≥ 0 [W].
        gear_nm: the reducer's load-dependent loss μ·|τ_load|·sign(q̇)
            (:func:`robots.chain.drive.gear_loss_torque_nm`) [N·m].
        gear_power_w: τ_gear·q̇ = μ·|τ_load|·|q̇| ≥ 0 [W].
    """

    rigid_body_nm: np.ndarray
    friction_nm: np.ndarray
    rotor_inertia_nm: np.ndarray
    friction_power_w: np.ndarray
    gear_nm: np.ndarray
    gear_power_w: np.ndarray

    @property
    def total_nm(self) -> np.ndarray:
        """τ_joint = rigid body + friction + gear loss + rotor inertia [N·m]."""
        return self.rigid_body_nm + self.friction_nm + self.gear_nm + self.rotor_inertia_nm


def rnea_torque_nm(robot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """The RNEA over samples, τ = A(q)·q̈ + J(q, q̇) + Q(q) (2.1) [N·m].

    A chain of revolute joints (every registered robot) goes through
    :func:`robots.model.chain_dynamics.chain_rnea`, all samples through each joint at once;
    another model through Pinocchio's ``rnea`` sample by sample (:func:`_rnea_per_sample`).
    Both give the same torques to round-off (tests/robots/model/test_chain_dynamics.py).

    Args:
        robot: a :class:`robots.model.robot.Robot` (its ``pin_model``, tool included).
        q, qd, qdd: joint position [rad], velocity [rad/s], acceleration [rad/s²].
            Shape (n_samples, n_joints).

    Returns:
        Shape (n_samples, n_joints).
    """
    model = robot.pin_model
    q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
    if q.ndim != 2 or q.shape[1] != model.nq or qd.shape != q.shape or qdd.shape != q.shape:
        raise MotionError(
            f"rnea_torque_nm: q {q.shape}, qd {qd.shape}, qdd {qdd.shape} must all be "
            f"(n_samples, {model.nq})"
        )
    chain = revolute_chain(model)
    if chain is not None:
        return chain_rnea(chain, q, qd, qdd)
    return _rnea_per_sample(model, q, qd, qdd)


def _rnea_per_sample(model: pin.Model, q, qd, qdd) -> np.ndarray:
    """:func:`rnea_torque_nm` through Pinocchio's ``rnea``, one sample at a time."""
    q, qd, qdd = (np.ascontiguousarray(a, dtype=float) for a in (q, qd, qdd))
    data = model.createData()
    rnea = pin.rnea
    # iterating rows with zip is cheaper than indexing q[k]; rnea returns a fresh array,
    # and one concatenate of them is cheaper than np.array of a list of rows
    rows = [rnea(model, data, qk, vk, ak) for qk, vk, ak in zip(q, qd, qdd, strict=True)]
    return np.concatenate(rows).reshape(q.shape) if rows else np.empty_like(q)


def inverse_dynamics(
    robot,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    joint_temperature_c: float | np.ndarray | None = None,
) -> JointTorques:
    """The nominal torque each motor delivers at its joint along a trajectory.

    Args:
        robot: a :class:`robots.model.robot.Robot`.
        q, qd, qdd: shape (n_samples, n_joints) [rad, rad/s, rad/s²].
        joint_temperature_c: gear temperature per joint for the friction [°C]; None: the
            drive data's reference temperature (the nominal robot).

    Returns:
        The torque split into rigid body, friction, gear loss and rotor inertia.
    """
    drive = robot.drive
    rigid = rnea_torque_nm(robot, q, qd, qdd)
    if robot.balancer is not None:
        rigid -= robot.balancer.torque_nm(q)  # the motor need not give what the spring gives
    qd = np.asarray(qd, dtype=float)
    friction = joint_friction_torque_nm(drive, qd, joint_temperature_c)
    gear = gear_loss_torque_nm(drive, rigid, qd)
    return JointTorques(
        rigid_body_nm=rigid,
        friction_nm=friction,
        rotor_inertia_nm=drive.reflected_rotor_inertia_kgm2 * np.asarray(qdd, dtype=float),
        # τ_f·q̇ = s(T)·(b·q̇² + c·|q̇|) (robots.chain.drive.joint_friction_power_w), one product
        friction_power_w=friction * qd,
        gear_nm=gear,
        gear_power_w=gear * qd,
    )


def trajectory_inverse_dynamics(robot, trajectory, joint_temperature_c=None) -> JointTorques:
    """:func:`inverse_dynamics` on a :class:`robots.motion.trajectory.Trajectory`."""
    return inverse_dynamics(robot, trajectory.q, trajectory.qd, trajectory.qdd, joint_temperature_c)


@dataclass(frozen=True)
class MechanicalEnergy:
    """Stored mechanical energy of the robot per sample [J]. Shape (n_samples,).

    Attributes:
        kinetic_j: ½·q̇ᵀA(q)q̇ of links and payload (Pinocchio).
        rotor_kinetic_j: ½·Σ N²·J_m·q̇² of the motor rotors.
        potential_j: gravity potential of links and payload (Pinocchio).
        balancer_j: spring energy of the balancer, −K_b·cos(q_axis) (zero without one).
    """

    kinetic_j: np.ndarray
    rotor_kinetic_j: np.ndarray
    potential_j: np.ndarray
    balancer_j: np.ndarray

    @property
    def total_j(self) -> np.ndarray:
        return self.kinetic_j + self.rotor_kinetic_j + self.potential_j + self.balancer_j


def mechanical_energy(robot, q: np.ndarray, qd: np.ndarray) -> MechanicalEnergy:
    """Kinetic and potential energy per sample, from Pinocchio's energy functions.

    Independent of :func:`rnea_torque_nm`: it uses ``pinocchio.computeKineticEnergy`` and
    ``computePotentialEnergy``, so ∫τ·q̇ dt = ΔE_total + friction and gear-loss work checks
    the torques.
    The balancer τ_bal = −K_b·sin q stores U = −K_b·cos q (τ_bal = −dU/dq).

    Args:
        robot: a :class:`robots.model.robot.Robot`.
        q, qd: shape (n_samples, n_joints).
    """
    q = np.ascontiguousarray(q, dtype=float)
    qd = np.ascontiguousarray(qd, dtype=float)
    model = robot.pin_model
    data = model.createData()
    n = q.shape[0]
    kin = np.empty(n)
    pot = np.empty(n)
    for k in range(n):
        kin[k] = pin.computeKineticEnergy(model, data, q[k], qd[k])
        pot[k] = pin.computePotentialEnergy(model, data, q[k])
    rotor = 0.5 * np.sum(robot.drive.reflected_rotor_inertia_kgm2 * qd * qd, axis=1)
    bal = np.zeros(n) if robot.balancer is None else robot.balancer.potential_energy_j(q)
    return MechanicalEnergy(kinetic_j=kin, rotor_kinetic_j=rotor, potential_j=pot, balancer_j=bal)
