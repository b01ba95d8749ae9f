"""Torque-limited time laws: the planned nominal torque keeps its bound and uses it.

The torque is computed independently of the planner's bounds: RNEA with Coriolis and
centrifugal terms, friction, rotor inertia and balancer on the sampled trajectory
(robots.model.dynamics), against TORQUE_MARGIN·N·τ_m,max.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from robots import load_robot
from robots.model.dynamic_limits import TORQUE_MARGIN
from robots.model.dynamics import trajectory_inverse_dynamics
from robots.model.kinematics import build_kinematics
from robots.motion import plan_instructions, plan_program
from robots.motion.frames import robtarget_at
from robots.rapid import parse_file
from robots.rapid.program import (
    AccSet,
    Frame,
    JointTarget,
    MoveInstruction,
    RobTarget,
    SourceRef,
    ToolData,
)
from tests.rapid_programs import FINE, GUN, speed, spot_data, zone

STATION_A = Path(__file__).resolve().parents[3] / "assets" / "stations" / "station_a"
TOOL0 = ToolData(
    True, Frame((0, 0, 0), (1, 0, 0, 0)), 0.001, (0, 0, 0.001), (1, 0, 0, 0), (0, 0, 0), "tool0"
)
#: per robot: the program's tooldata and a configuration well inside the working range
CASES = {
    "irb6640": (GUN, np.radians([0.0, 10.0, -10.0, 0.0, 40.0, 0.0])),
    "ur5": (TOOL0, np.array([0.2, -1.2, 1.5, -1.8, -1.5, 0.3])),
    "ur10": (TOOL0, np.array([0.2, -1.2, 1.5, -1.8, -1.5, 0.3])),
}


def robtarget(kin, q, tool: ToolData, name: str) -> RobTarget:
    return robtarget_at(kin, q, tool, name)


def random_program(kin, tool, base, rng, n_moves: int = 6):
    """Joint and linear moves with zones and an AccSet between random configurations."""
    acc = float(rng.choice([100.0, 60.0]))
    out = [AccSet(acc, 100.0, SourceRef("t.mod", 1, 1))]
    for k in range(n_moves):
        q = base + rng.uniform(-0.4, 0.4, 6)
        kind = str(rng.choice(["MoveJ", "MoveAbsJ", "MoveL", "SpotL"]))
        target = (
            JointTarget(tuple(float(v) for v in q), (9e9,) * 6, f"j{k}")
            if kind == "MoveAbsJ"
            else robtarget(kin, q, tool, f"p{k}")
        )
        z = FINE if kind == "SpotL" else zone(float(rng.choice([0.0, 20.0, 100.0])))
        v = float(rng.choice([0.5, 1.5, 3.0]))
        out.append(
            MoveInstruction(
                kind,
                target,
                speed(v),
                z if z.pzone_tcp_m > 0 else FINE,
                tool,
                None,
                None,
                spot_data(1, tip_force_n=3500.0) if kind == "SpotL" else None,
                SourceRef("t.mod", k + 2, 5),
            )
        )
    return out


def torque_share(robot, traj) -> np.ndarray:
    """|τ| / (TORQUE_MARGIN·N·τ_m,max) per sample. Shape (n_samples, n_joints)."""
    tau = trajectory_inverse_dynamics(robot, traj).total_nm
    return np.abs(tau) / (TORQUE_MARGIN * robot.limits.max_torque_nm)


@pytest.mark.parametrize("name", sorted(CASES))
def test_random_programs_keep_the_torque_bound_on_a_dense_grid(name, rng):
    """Seeded random programs (joint moves from rest and from zone hand-overs, lines, corners,
    AccSet) sampled at 2 kHz, twice the planner's own check spacing: the nominal torque never
    exceeds TORQUE_MARGIN·N·τ_m,max. No tolerance: the bound's own reserves (the 1 % of
    TORQUE_CHECK_SHARE on lines, the shrink-and-replan check of hand-overs) are for this."""
    robot = load_robot(name)
    kin = build_kinematics(robot)
    tool, base = CASES[name]
    worst = 0.0
    for _ in range(3):
        ins = random_program(kin, tool, base, rng)
        traj = plan_instructions(ins, robot, base, sample_rate_hz=2000.0)
        worst = max(worst, float(np.max(torque_share(robot, traj))))
    assert worst <= 1.0, f"{name}: torque / bound {worst:.4f}"
    if name == "irb6640":
        # and the bound is used, not avoided: some axis goes past half of it (the URs' joint
        # speed limits and mechanical acceleration caps bind before their torque does: 0.45)
        assert worst > 0.5, f"{name}: torque / bound only {worst:.3f}"


@pytest.fixture(scope="module")
def irb6640():
    return load_robot("irb6640")


@pytest.mark.parametrize("module", ["r1.mod", "r4.mod"])
def test_station_a_cycles_keep_and_use_the_torque_bound(irb6640, module):
    """Station A at 1 kHz: the nominal torque stays within the bound on every axis, and the
    fastest long moves run near the torque limit (an ABB controller's QuickMove does): some
    axis reaches >= 70 % of N·τ_m,max in the cycle (the worst-sign box stopped at 45 %)."""
    traj = plan_program(parse_file(STATION_A / module), irb6640)
    share = torque_share(irb6640, traj)
    assert np.max(share) <= 1.0, f"{module}: {np.max(share, axis=0)}"
    of_limit = share * TORQUE_MARGIN
    long_moves = [p for p in traj.instructions if p.duration_s > 0.8 and "Move" in p.instruction]
    best = 0.0
    for p in long_moves:
        inside = (traj.t >= p.start_s) & (traj.t <= p.start_s + p.duration_s)
        best = max(best, float(np.max(of_limit[inside])))
    if module == "r1.mod":
        # The issue's bar is for the station's fastest long moves: R1's (the busiest robot's)
        # long transfers. R4's long moves are MoveL v2500 transfers held by the TCP speed, not
        # the torque (measured 0.66 of the limit), so the bar is not R4's.
        assert best >= 0.70, f"{module}: best move reaches {best:.3f} of the torque limit"


def test_mujoco_plant_never_saturates_on_station_a(irb6640):
    """The MuJoCo plant (±4 % mass, ±3 % inertia, ±5 % payload against the nominal model)
    tracks the planned Station A R4 cycle without hitting its motor torque limit on any step:
    the 10 % torque margin covers the model error."""
    from robots.energy.run import run_program

    record = run_program(parse_file(STATION_A / "r4.mod"), irb6640, seed=0)
    assert record.plant is not None
    assert np.all(record.plant.saturation_fraction == 0.0), record.plant.saturation_fraction
    warnings = [w for d in record.datasets.values() for w in d.warnings]
    assert not [w for w in warnings if "saturat" in w], warnings


def test_heavier_torque_bound_means_slower_joint_moves():
    """A joint move from rest is bound by torque: with 20 % less torque margin the same move
    cannot be faster, and a torque-bound one gets slower (the bound is not cosmetic)."""
    from robots.model.dynamic_limits import joint_line_limits

    robot = load_robot("irb6640")
    q0 = np.radians([0.0, -30.0, -10.0, 0.0, 40.0, 0.0])
    q1 = np.radians([20.0, 35.0, -30.0, 15.0, 55.0, 30.0])
    v_max = np.asarray(robot.limits.max_velocity_rad_s)
    v_a, a_a = joint_line_limits(robot, q0, q1, v_max, TORQUE_MARGIN)
    v_b, a_b = joint_line_limits(robot, q0, q1, v_max, 0.8 * TORQUE_MARGIN)
    assert a_b < a_a and v_b <= v_a
    assert math.isfinite(a_a)
