"""Benchmark: the ten-station stand-in line of Paper C (assets/lines/line_b.json).

1. 10⁵ cycles under each policy (goal: ≤ 2 s each on one core): the station times X_{z,k}
   are drawn once (timed separately), then :func:`stations.line.simulate.simulate_line`
   runs policies 0, 1, 2 (the line's buffers: 0 between stations, so policy 2 walks the
   blocking recursion cycle by cycle; the ideal-buffer closed form is timed too). CPU time
   of this process: the machine may be shared.
2. The whole line optimisation, :func:`stations.line.optimize.optimise_line` (goal: ≤ 60 s
   on 2 cores), wall and CPU time, with each way cleaning enters the chance constraints
   (``bounded``, the default of ``esig line optimize``; ``normal``, that of paper-c).

Prints each time with its ratio to the goal.

    .venv/bin/python scripts/bench_line.py [--line assets/lines/line_b.json] [--library LIB]
"""

from __future__ import annotations

import argparse
import time

from robots.assets import ASSETS_DIR
from stations.line.line_file import load_line
from stations.line.optimize import (
    CLEANING_MODELS,
    default_plan,
    even_split,
    optimise_line,
    simulate_plans,
)
from stations.line.simulate import simulate_line

N_CYCLES = 100_000
POLICY_GOAL_S = 2.0
OPTIMISE_GOAL_S = 60.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--line", default=str(ASSETS_DIR / "lines" / "line_b.json"))
    ap.add_argument("--library", help="signature library for RAPID-folder stations")
    args = ap.parse_args()
    line = load_line(args.line, library=args.library)
    gammas = even_split(line.gamma, line.n_stations)
    plans = [default_plan(s, line.aim_s, g) for s, g in zip(line.stations, gammas, strict=True)]
    t0 = time.perf_counter()
    x, _ = simulate_plans(line, plans, N_CYCLES, 0, line.aim_s)
    print(
        f"draw X of {line.n_stations} stations x {N_CYCLES} cycles: "
        f"{time.perf_counter() - t0:.3f} s"
    )
    for policy in (0, 1, 2):
        t0, c0 = time.perf_counter(), time.process_time()
        run = simulate_line(x, policy, line.aim_s, line.buffers)
        dt, wall = time.process_time() - c0, time.perf_counter() - t0
        print(
            f"policy {policy}, buffers {set(line.buffers)}: CPU {dt:.3f} s (wall {wall:.3f} s) "
            f"for {N_CYCLES} cycles ({dt / POLICY_GOAL_S:.3f} of the {POLICY_GOAL_S:g} s goal); "
            f"mean {run.mean_s:.3f} s"
        )
    c0 = time.process_time()
    simulate_line(x, 2, line.aim_s, [None] * (line.n_stations - 1))
    dt = time.process_time() - c0
    print(f"policy 2, ideal buffers (closed form): {dt:.3f} s ({dt / POLICY_GOAL_S:.3f} of goal)")
    for cleaning in CLEANING_MODELS:
        w0, c0 = time.perf_counter(), time.process_time()
        res = optimise_line(line, n_cycles=N_CYCLES, cleaning=cleaning)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        print(
            f"optimise_line {line.name}, cleaning {cleaning}: wall {wall:.1f} s "
            f"({wall / OPTIMISE_GOAL_S:.2f} of the {OPTIMISE_GOAL_S:g} s goal), CPU of this "
            f"process {cpu:.1f} s; relative energy {res.relative_energy:.3f}"
        )


if __name__ == "__main__":
    main()
