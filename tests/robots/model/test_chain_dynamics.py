"""The batched RNEA against Pinocchio's ``rnea``, sample by sample.

The bar is 1e-10 of each joint's torque scale N·τ_m,max: the two recursions add the same
terms in a different order (Pinocchio in 6-D spatial algebra, chain_rnea in 3-vectors about
the joint origins), so they differ by round-off (seen: ≤ 5.1e-16 of the scale); a missing
term of the dynamics shows far above it: without the gyroscopic term ω × (I_O·ω) the IRB 6640's
torques on these states are off by 0.11 of the scale (``test_a_dropped_term_is_seen``).
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

import robots.model.chain_dynamics as chain_dynamics
import robots.model.dynamics as dynamics
from robots.model.chain_dynamics import chain_rnea
from robots.model.dynamics import _rnea_per_sample, inverse_dynamics, rnea_torque_nm
from robots.model.registry import available_tools, registered_robots
from robots.model.revolute_chain import RevoluteChain, revolute_chain, supports
from robots.model.robot import cached_robot
from robots.model.tool import Tool
from robots.rapid.program import Frame, ToolData

STATION_A = Path(__file__).resolve().parents[3] / "assets" / "stations" / "station_a"
#: round-off bar, relative to N·τ_m,max per joint (the module docstring)
TOL = 1e-10


def _tload(robot, rng) -> Tool:
    """A ``\\TLoad`` payload: mass up to the rated payload, the centre of gravity off every
    axis, principal axes tilted (a full inertia matrix in flange axes)."""
    mass = float(rng.uniform(0.3, 0.9) * robot.spec.payload_kg)
    aom = rng.normal(size=4)
    data = ToolData(
        True,
        Frame((0.0, 0.0, 0.2), (1.0, 0.0, 0.0, 0.0)),
        mass,
        tuple(rng.uniform(-0.2, 0.2, 3)),
        tuple(aom / np.linalg.norm(aom)),
        tuple(mass * rng.uniform(0.005, 0.02, 3)),
        "tPayload",
    )
    return Tool.from_tooldata(data)


def _states(robot, n: int, rng):
    """Random states over the joint ranges, at up to the velocity and acceleration limits."""
    lim = robot.limits
    lo, hi = lim.position_min_rad, lim.position_max_rad
    q = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi), (n, robot.dof))
    qd = rng.uniform(-1.0, 1.0, (n, robot.dof)) * lim.max_velocity_rad_s
    qdd = rng.uniform(-1.0, 1.0, (n, robot.dof)) * lim.max_acceleration_rad_s2
    return q, qd, qdd


def _worst(robot, got, want) -> float:
    """Largest |Δτ_j| / (N·τ_m,max,j)."""
    return float(np.max(np.abs(got - want) / robot.limits.max_torque_nm))


def _robots_and_loads():
    cases = []
    for name in registered_robots():
        for tool in (None, *available_tools(name)):
            cases.append((name, tool, False))
        cases.append((name, None, True))
    return cases


@pytest.mark.parametrize(("name", "tool", "tload"), _robots_and_loads())
def test_equals_pinocchio_on_random_states(name, tool, tload, rng):
    robot = cached_robot(name, tool)
    if tload:
        robot = robot.carrying(_tload(robot, rng))
    assert supports(robot.pin_model)
    q, qd, qdd = _states(robot, 400, rng)
    got = rnea_torque_nm(robot, q, qd, qdd)
    want = _rnea_per_sample(robot.pin_model, q, qd, qdd)
    assert _worst(robot, got, want) <= TOL
    # and the states load the dynamics: the torques reach a good part of their scale
    assert np.max(np.abs(want) / robot.limits.max_torque_nm) > 0.3


@pytest.fixture(scope="module")
def station_a_r4():
    """Station A's R4 cycle as the energy chain gets it: planned, carrying its tooldata."""
    from robots.motion import plan_program
    from robots.rapid import parse_file

    robot = cached_robot("irb6640")
    traj = plan_program(parse_file(STATION_A / "r4.mod"), robot)
    return robot.carrying(traj.tool), traj


def test_station_a_torques_equal_pinocchio_with_the_added_terms(station_a_r4, monkeypatch):
    # the whole nominal torque: RNEA minus the balancer, friction, gear loss, rotor inertia
    robot, traj = station_a_r4
    got = inverse_dynamics(robot, traj.q, traj.qd, traj.qdd)
    monkeypatch.setattr(dynamics, "revolute_chain", lambda model: None)  # Pinocchio's loop
    want = inverse_dynamics(robot, traj.q, traj.qd, traj.qdd)
    for field in ("rigid_body_nm", "friction_nm", "gear_nm", "rotor_inertia_nm", "total_nm"):
        assert _worst(robot, getattr(got, field), getattr(want, field)) <= TOL, field
    # the powers scale the torques by q̇ ≤ 3.5 rad/s: the same bar in watts per N·m·rad/s
    for field in ("friction_power_w", "gear_power_w"):
        worst = float(np.max(np.abs(getattr(got, field) - getattr(want, field))))
        assert worst <= TOL * float(np.max(robot.limits.max_torque_nm)) * 3.5, field


def test_a_dropped_term_is_seen(monkeypatch, rng):
    """The comparison can fail: without the gyroscopic term ω × (I_O·ω) the torques of the
    same random states are off by far more than the bar."""
    robot = cached_robot("irb6640")
    q, qd, qdd = _states(robot, 200, rng)
    want = _rnea_per_sample(robot.pin_model, q, qd, qdd)
    chain = RevoluteChain.of(robot.pin_model)
    assert _worst(robot, chain_rnea(chain, q, qd, qdd), want) <= TOL
    monkeypatch.setattr(chain_dynamics, "cross", lambda a, b: (0.0 * a[0], 0.0 * a[1], 0.0 * a[2]))
    assert _worst(robot, chain_rnea(chain, q, qd, qdd), want) > 1e6 * TOL


def _skew_tree(prismatic: bool = False) -> pin.Model:
    """Revolute joints about skew axes with tilted placements, random bodies, a branch (joint
    4 hangs on joint 2, as joint 3 does), armature and a tilted gravity: the general case."""
    rng = np.random.default_rng(7)
    model = pin.Model()
    ids = [0]
    for k, parent in enumerate([0, 1, 2, 2, 4]):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        place = pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.5, 0.5, 3))
        joint = (
            pin.JointModelPrismaticUnaligned(axis)
            if prismatic and k == 3
            else [pin.JointModelRX(), pin.JointModelRevoluteUnaligned(axis), pin.JointModelRY()][
                k % 3
            ]
        )
        jid = model.addJoint(ids[parent], joint, place, f"j{k}")
        model.appendBodyToJoint(jid, pin.Inertia.Random(), pin.SE3.Identity())
        ids.append(jid)
    model.armature = rng.uniform(0.0, 0.5, model.nv)
    model.gravity = pin.Motion(np.array([1.0, -2.0, -9.0]), np.zeros(3))
    return model


def test_skew_axes_a_branch_armature_and_tilted_gravity(rng):
    model = _skew_tree()
    assert supports(model)
    q, qd, qdd = (rng.uniform(-3.0, 3.0, (300, model.nq)) for _ in range(3))
    got = chain_rnea(revolute_chain(model), q, qd, qdd)
    want = _rnea_per_sample(model, q, qd, qdd)
    # Random unit-scale bodies: torques of order 100 N·m; round-off relative to the largest
    assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want))


def test_other_joints_go_through_pinocchio(rng):
    model = _skew_tree(prismatic=True)
    assert not supports(model) and revolute_chain(model) is None
    q, qd, qdd = (rng.uniform(-1.0, 1.0, (50, model.nq)) for _ in range(3))
    got = rnea_torque_nm(SimpleNamespace(pin_model=model), q, qd, qdd)
    data = model.createData()
    want = np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, qdd, strict=True)])
    assert np.array_equal(got, want)
