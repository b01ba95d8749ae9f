"""Planning cost of robots.motion on Station A's R1 program (IRB 6640): one run, CPU seconds.

Prints the cost per move and per output sample, split into planning (IK, ruckig, path time
laws, torque bounds and checks) and sampling (evaluation plus Pinocchio TCP kinematics), the
IK cost per call, and the planner's cost per move beside the bare TOPP-RA call it is built on
(robots.motion.topp.topp_law on the same path, timed where the planner starts a linear
group's time law and left out of the planning time; ratio printed), and how many time laws
used the grid law and how many the section-law fallback (robots.motion.time_law.LAWS_USED).

Usage: python scripts/bench_motion.py [program.mod]
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
import toppra  # noqa: F401  (imported here: its 0.3-1 s would otherwise land in the first call)

from robots import load_robot
from robots.model.kinematics import build_kinematics, solve_ik
from robots.motion import MotionSettings, start_of_cycle, time_law, topp
from robots.motion.planner import plan_timeline
from robots.motion.sampling import sample_timeline
from robots.rapid import parse_file

DEFAULT = Path(__file__).resolve().parents[1] / "assets" / "stations" / "station_a" / "r1.mod"


def main() -> None:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT
    robot = load_robot("irb6640")
    program = parse_file(path, vmax_m_s=robot.max_tcp_speed_m_s)
    kin = build_kinematics(robot)
    q0 = start_of_cycle(program, robot)
    n_moves = len(program.moves)

    topp_cost = {"calls": 0, "cpu_s": 0.0}
    grid_law = time_law.grid_law

    def grid_law_beside_topp(path, spline, derivs, lim, *args, **kwargs):
        # the bare TOPP-RA call on the group's path, once per group: for its law from rest at
        # the path's start (a lead-in corner plans that one too, as its fine-point option)
        if tuple(args[:2]) == (0.0, 0.0):
            c0 = time.process_time()
            topp.topp_law(path, spline, derivs, lim)
            topp_cost["calls"] += 1
            topp_cost["cpu_s"] += time.process_time() - c0
        return grid_law(path, spline, derivs, lim, *args, **kwargs)

    time_law.grid_law = grid_law_beside_topp

    start = time.process_time()
    tl, state = plan_timeline(kin, robot, program.instructions, q0, MotionSettings(), 1.4)
    plan_s = time.process_time() - start - topp_cost["cpu_s"]
    start = time.process_time()
    traj = sample_timeline(kin, robot, tl, 1000.0, state)
    sample_s = time.process_time() - start

    rng = np.random.default_rng(0)
    qs = rng.uniform(kin.position_min_rad, kin.position_max_rad, size=(200, 6))
    poses = [kin.flange_pose(q) for q in qs]
    confs = [kin.configuration(q) for q in qs]
    start = time.process_time()
    for pose, conf in zip(poses, confs, strict=True):
        solve_ik(kin, pose, conf)
    ik_s = (time.process_time() - start) / len(qs)

    print(
        f"program: {path.name}, {n_moves} moves, planned duration {traj.duration_s:.3f} s, "
        f"{traj.n_samples} samples at 1 kHz"
    )
    print(f"planning: {plan_s * 1e3:.0f} ms CPU ({plan_s / n_moves * 1e3:.1f} ms per move)")
    print(
        f"sampling: {sample_s * 1e3:.0f} ms CPU ({sample_s / traj.n_samples * 1e6:.1f} us "
        "per sample)"
    )
    print(
        f"total: {(plan_s + sample_s) * 1e3:.0f} ms CPU = "
        f"{(plan_s + sample_s) / traj.duration_s:.3f} s CPU per s of motion"
    )
    print(f"closed-form IK with confdata: {ik_s * 1e6:.0f} us per call")
    if topp_cost["calls"]:
        per_call = topp_cost["cpu_s"] / topp_cost["calls"]
        per_move = plan_s / n_moves
        per_group = plan_s / topp_cost["calls"]
        print(
            f"planner {per_move * 1e3:.1f} ms per move vs bare TOPP-RA {per_call * 1e3:.1f} ms "
            f"per call ({topp_cost['calls']} calls): ratio {per_move / per_call:.1f}; planner "
            f"per linear group (one TOPP-RA call each) {per_group * 1e3:.1f} ms: ratio "
            f"{per_group / per_call:.1f}"
        )
    print(f"time laws: {dict(sorted(time_law.LAWS_USED.items()))} (grid law, section fallback)")
    print(f"load average {', '.join(f'{x:.1f}' for x in os.getloadavg())} on {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
