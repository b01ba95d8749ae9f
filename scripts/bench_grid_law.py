"""CPU of the grid time law (robots.motion.jerk_law.grid_law) and of HiGHS inside it.

Plans Station A's programs (default: r1.mod … r4.mod, IRB 6640) once, keeping the inputs of
every grid law the planner asks for (a joint→linear lead-in's ``cache`` left out: each law
alone), then replays those laws REPS times, each law's CPU taken as its median over the
replays. Prints the laws, the CPU per law, HiGHS's run() CPU per law (its share) and runs per
law (a pass solved again after its lazy rows grew counts twice: robots.motion.grid_lp), and
the laws' total duration (two versions given the same inputs: the same sum if their laws are).

Usage: python scripts/bench_grid_law.py [program.mod ...] [--reps N]
"""

from __future__ import annotations

import argparse
import sys
import time
import types
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import robots.motion.grid_lp as grid_lp  # noqa: E402
import robots.motion.jerk_law as jerk_law  # noqa: E402
from robots import load_robot  # noqa: E402
from robots.model.kinematics import build_kinematics  # noqa: E402
from robots.motion import MotionSettings, start_of_cycle, time_law  # noqa: E402
from robots.motion.planner import plan_timeline  # noqa: E402
from robots.rapid import parse_file  # noqa: E402

DEFAULT = [ROOT / "assets" / "stations" / "station_a" / f"r{k}.mod" for k in range(1, 5)]


def captured_laws(path: Path) -> list[tuple]:
    """The inputs (path, spline, derivs, lim, s_start, v_start) of every grid law that
    planning the program at ``path`` asks for."""
    robot = load_robot("irb6640")
    program = parse_file(path, vmax_m_s=robot.max_tcp_speed_m_s)
    kin = build_kinematics(robot)
    laws = []
    real = time_law.grid_law

    def spy(path, spline, derivs, lim, s_start=0.0, v_start=0.0, cache=None):
        laws.append((path, spline, derivs, lim, s_start, v_start))
        return real(path, spline, derivs, lim, s_start, v_start, cache)

    time_law.grid_law = spy
    try:
        q0 = start_of_cycle(program, robot)
        plan_timeline(kin, robot, program.instructions, q0, MotionSettings(), 1.4)
    finally:
        time_law.grid_law = real
    return laws


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("programs", nargs="*", type=Path, default=DEFAULT)
    parser.add_argument("--reps", type=int, default=5)
    args = parser.parse_args()
    laws = [law for path in args.programs for law in captured_laws(path)]
    run_cpu = [0.0, 0]
    bindings = grid_lp.highspy

    class Timed:
        """A HiGHS object whose run() adds its CPU to run_cpu."""

        def __init__(self):
            self.highs = bindings._Highs()

        def __getattr__(self, name):
            return getattr(self.highs, name)

        def run(self):
            start = time.process_time()
            status = self.highs.run()
            run_cpu[0] += time.process_time() - start
            run_cpu[1] += 1
            return status

    names = {k: getattr(bindings, k) for k in dir(bindings) if not k.startswith("__")}
    grid_lp.highspy = types.SimpleNamespace(**{**names, "_Highs": Timed})
    cpu = np.zeros((args.reps, len(laws)))
    try:
        for rep in range(args.reps):
            for k, law in enumerate(laws):
                start = time.process_time()
                jerk_law.grid_law(*law)
                cpu[rep, k] = time.process_time() - start
    finally:
        grid_lp.highspy = bindings
    n = args.reps * len(laws)
    per_law = np.median(cpu, axis=0)
    total_s = sum(p.duration_s for law in laws if (p := jerk_law.grid_law(*law)) is not None)
    programs = ", ".join(path.name for path in args.programs)
    print(f"programs: {programs}; {len(laws)} grid laws, {args.reps} replays")
    print(f"grid_law: {per_law.mean() * 1e3:.2f} ms CPU per law (median over the replays)")
    print(
        f"HiGHS run(): {run_cpu[0] / n * 1e3:.2f} ms CPU per law "
        f"({run_cpu[0] / cpu.sum():.0%} of grid_law), {run_cpu[1] / n:.2f} runs per law"
    )
    print(f"laws' total duration: {total_s:.9f} s")


if __name__ == "__main__":
    main()
