"""Linear moves against the time-optimal bound: planned duration / TOPP-RA duration.

The bound is TOPP-RA on the same joint path under the same joint velocity, acceleration
and torque limits (robots.motion.topp.torque_line_time_bound_s) and the TCP-speed limit,
without a jerk limit (2000 grid points): a jerk-limited plan cannot beat it.
Move: Q_A -> Q_B of tests/robots/motion/test_planner.py (1.1 m MoveL of the
IRB 6640 with the spot gun), and a z50 corner Q_A -> Q_B -> Q_C (v, then v/2).

Usage: python scripts/bench_motion_topp.py
"""

from __future__ import annotations

import math
import time

import numpy as np

from robots import load_robot
from robots.model.kinematics import build_kinematics
from robots.motion import frame_matrix, plan_instructions
from robots.motion.frames import robtarget_at
from robots.motion.time_law import LAWS_USED
from robots.motion.topp import torque_line_time_bound_s
from robots.rapid.program import (
    Frame,
    MoveInstruction,
    RobTarget,
    SourceRef,
    SpeedData,
    ToolData,
    ZoneData,
)

FINE = ZoneData(True, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, "fine")
Z50 = ZoneData(False, 0.05, 0.075, 0.075, math.radians(7.5), 0.075, math.radians(7.5), "z50")
GUN = ToolData(
    True,
    Frame((0.45, 0.0, 0.35), (1.0, 0.0, 0.0, 0.0)),
    150.0,
    (0.3, 0.0, 0.2),
    (1.0, 0.0, 0.0, 0.0),
    (6.5, 10.0, 12.5),
    "tGun",
)
Q_A = np.radians([0.0, 10.0, -20.0, 0.0, 40.0, 0.0])
Q_B = np.radians([30.0, 20.0, -10.0, 20.0, 50.0, -30.0])
Q_C = np.radians([40.0, 5.0, -30.0, 10.0, 60.0, -20.0])
V_ORI = math.radians(500.0)


def robtarget(kin, q, name: str) -> RobTarget:
    return robtarget_at(kin, q, GUN, name)


def move(target, v, zone=FINE, line=1):
    return MoveInstruction(
        "MoveL",
        target,
        SpeedData(v, V_ORI, 5.0, math.radians(1000.0), None),
        zone,
        GUN,
        None,
        None,
        None,
        SourceRef("bench.mod", line, 5),
    )


def toppra_time(kin, robot, q_start, target_pose, tool, v_tcp):
    """Time-optimal duration of the MoveL without a jerk limit (TOPP-RA, 2000 points) under
    the planner's joint speed and acceleration limits and the joint torque bound."""
    return torque_line_time_bound_s(kin, robot, q_start, target_pose, tool, v_tcp, V_ORI)


def main() -> None:
    robot = load_robot("irb6640")
    kin = build_kinematics(robot)
    tb, tc = robtarget(kin, Q_B, "pB"), robtarget(kin, Q_C, "pC")
    print("v_tcp [m/s]  planned [s]  TOPP-RA bound [s]  ratio  z50 corner [s]  plan CPU [ms]")
    for v in (0.1, 0.2, 0.5, 1.0, 1.5, 2.0):
        c0 = time.process_time()
        ours = plan_instructions([move(tb, v)], robot, Q_A, sample_rate_hz=1000.0).duration_s
        cpu = time.process_time() - c0
        bound = toppra_time(kin, robot, Q_A, frame_matrix(tb.frame), frame_matrix(GUN.tframe), v)
        corner = plan_instructions(
            [move(tb, v, Z50), move(tc, 0.5 * v, line=2)], robot, Q_A, sample_rate_hz=1000.0
        ).duration_s
        print(
            f"{v:11.1f}  {ours:11.3f}  {bound:17.3f}  {ours / bound:5.2f}  {corner:14.3f}"
            f"  {cpu * 1e3:13.0f}"
        )
    print(f"time laws: {dict(sorted(LAWS_USED.items()))} (grid law, section fallback)")


if __name__ == "__main__":
    main()
