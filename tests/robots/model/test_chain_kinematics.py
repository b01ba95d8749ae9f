"""The vectorised chain kinematics against Pinocchio, sample by sample, and against itself."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robots.model.chain_kinematics import point_kinematics
from robots.model.registry import registered_robots
from robots.model.revolute_chain import supports
from robots.model.robot import cached_robot
from robots.motion.sampling import _tcp_kinematics_per_sample, tcp_kinematics

# Round-off: positions of order 3 m, velocities of order 10 m/s and accelerations of order
# 300 m/s² in these random states, each summed over six joints; 1e-12 relative of those
# leaves room for the different order of the products (seen: 6e-14 m/s² at most).
TOL = 1e-12


def _states(n: int, seed: int, nq: int = 6):
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-3.0, 3.0, (n, nq)),
        rng.uniform(-3.0, 3.0, (n, nq)),
        rng.uniform(-20.0, 20.0, (n, nq)),
        rng.uniform(-0.5, 0.5, (n, 3)),
    )


def _close(a, b) -> None:
    for x, y in zip(a, b, strict=True):
        scale = max(float(np.max(np.abs(y))), 1.0)
        assert np.max(np.abs(x - y)) <= TOL * scale


@pytest.mark.parametrize("name", registered_robots())
def test_equals_pinocchio_sample_by_sample(name):
    robot = cached_robot(name)
    assert supports(robot.pin_model)
    q, qd, qdd, offset = _states(300, seed=1)
    got = point_kinematics(robot.pin_model, robot.flange_frame_id, q, qd, qdd, offset)
    want = _tcp_kinematics_per_sample(robot.pin_model, robot.flange_frame_id, q, qd, qdd, offset)
    _close(got, want)
    # one offset for every sample, as the planner passes a single tool
    got = point_kinematics(robot.pin_model, robot.flange_frame_id, q, qd, qdd, offset[0])
    want = _tcp_kinematics_per_sample(robot.pin_model, robot.flange_frame_id, q, qd, qdd, offset[0])
    _close(got, want)


def test_every_frame_of_a_robot():
    # frames on the base (no joint to go through), on every link and on the flange
    robot = cached_robot("ur5")
    model = robot.pin_model
    q, qd, qdd, offset = _states(40, seed=6)
    for frame in range(model.nframes):
        got = point_kinematics(model, frame, q, qd, qdd, offset)
        _close(got, _tcp_kinematics_per_sample(model, frame, q, qd, qdd, offset))


def _unaligned_model(prismatic: bool = False) -> tuple[pin.Model, int]:
    """Four joints about skew axes (and optionally a prismatic one), with offsets and tilted
    placements: the general case of the recursion."""
    rng = np.random.default_rng(5)
    model = pin.Model()
    parent = 0
    for k in range(4):
        axis = rng.normal(size=3)
        place = pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.5, 0.5, 3))
        if prismatic and k == 2:
            joint = pin.JointModelPrismaticUnaligned(axis / np.linalg.norm(axis))
        else:
            joint = pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis))
        parent = model.addJoint(parent, joint, place, f"j{k}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    tip = pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.3, 0.3, 3))
    frame = model.addFrame(pin.Frame("tip", parent, 0, tip, pin.FrameType.OP_FRAME))
    return model, frame


def test_skew_axes_and_a_tilted_frame():
    model, frame = _unaligned_model()
    assert supports(model)
    q, qd, qdd, offset = _states(200, seed=2, nq=4)
    got = point_kinematics(model, frame, q, qd, qdd, offset)
    _close(got, _tcp_kinematics_per_sample(model, frame, q, qd, qdd, offset))


def test_other_joints_go_through_pinocchio():
    model, frame = _unaligned_model(prismatic=True)
    assert not supports(model)
    q, qd, qdd, offset = _states(50, seed=3, nq=4)
    got = tcp_kinematics(model, frame, q, qd, qdd, offset)
    want = _tcp_kinematics_per_sample(model, frame, q, qd, qdd, offset)
    for x, y in zip(got, want, strict=True):
        assert np.array_equal(x, y)


def test_velocity_and_acceleration_are_the_derivatives_of_the_position():
    # an independent check of the recursion's physics: along q(t) = q0 + b·sin(ωt), central
    # differences of the position give the velocity and of the velocity the acceleration;
    # with h = 1e-5 s their truncation error is h²/6·(third derivative) ~ 1e-8 relative
    robot = cached_robot("irb6640")
    t = np.linspace(0.0, 1.0, 201)
    rng = np.random.default_rng(4)
    q0, b, w = rng.uniform(-1, 1, 6), rng.uniform(0.2, 0.8, 6), rng.uniform(1.0, 3.0, 6)

    def at(tt):
        tt = tt[:, None]
        return (
            q0 + b * np.sin(w * tt),
            b * w * np.cos(w * tt),
            -b * w * w * np.sin(w * tt),
        )

    h = 1e-5
    offset = np.array([0.45, 0.0, 0.35])
    frame = robot.flange_frame_id
    p_hi, v_hi, _ = point_kinematics(robot.pin_model, frame, *at(t + h), offset)
    p_lo, v_lo, _ = point_kinematics(robot.pin_model, frame, *at(t - h), offset)
    _, v, a = point_kinematics(robot.pin_model, frame, *at(t), offset)
    assert np.max(np.abs((p_hi - p_lo) / (2 * h) - v)) <= 1e-6 * np.max(np.abs(v))
    assert np.max(np.abs((v_hi - v_lo) / (2 * h) - a)) <= 1e-6 * np.max(np.abs(a))
