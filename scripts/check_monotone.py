"""Survey: does a slower setting ever plan an operation faster? (the time law's monotonicity)

    python scripts/check_monotone.py [--station DIR] [--robots R1 R2] [--points 16]
                                     [--tolerance 0.005] [--json OUT.json]

Every move operation of the station's modules, from the configuration the whole cycle plans
it at (``PipelineEvaluator.prepare``), is planned duration-only (``scan_duration_s``, the
sweeps' own scan) at ``--points`` settings of AccSet Acc and of v_tcp, geometric from the
programmed value down to 1/8 of it (or the controller's floor). Lowering a setting can only
lengthen the time-optimal motion, so a duration that falls by more than ``--tolerance``
(relative; 0.5 % by default, above the scan's 4 ms sampling on a 1 s move) from one setting
to the next slower one means the law at the faster setting is slower than it has to be (the
grid law's successive LPs can end at different laws from equal optima). Such a point makes
a sweep non-monotone and a signature poor (robots/motion/MOTION.md).

Prints each such step (operation, parameter, setting, the two durations) and a summary: how
many steps, the largest relative drop, the plans made. Exit 0 always: this is a survey, not a
gate. Measured on Station A at the commit that added it: 1 step of 1504 plans (R2.op07,
AccSet 100 % 3.248 s against 89.8 % 3.224 s, −0.74 %); the commit before the grid law's
start basis (54ad211) had 4, the largest −8.9 % (R1.op06 and R2.op12 at AccSet 72.5 %).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--station", default=str(ROOT / "assets" / "stations" / "station_a"))
    parser.add_argument("--robots", nargs="*", default=None, help="default: every robot")
    parser.add_argument("--points", type=int, default=16, help="settings per parameter")
    parser.add_argument("--tolerance", type=float, default=0.005, help="relative drop allowed")
    parser.add_argument("--json", default=None, help="write every operation's durations here")
    args = parser.parse_args()

    from sigfit import operations
    from sigfit.pipeline import PipelineEvaluator
    from stations.rapid_io.build import parse_robot_programs
    from stations.rapid_io.description import load_station_description

    description = load_station_description(args.station)
    placements = {p.name: p for p in description.robots}
    robots_ops = [
        r
        for r in parse_robot_programs(description)
        if args.robots is None or r.robot in args.robots
    ]
    survey, steps, n_plans = {}, [], 0
    for r in robots_ops:
        p = placements[r.robot]
        evaluator = PipelineEvaluator(p.model, p.tool, datasets=("simulated",))
        ops = operations(r.program)
        contexts = evaluator.prepare(r.program, ops)
        for op in ops:
            for parameter in ("acc", "v_tcp"):
                ref, low = op.reference_value(parameter), op.lowest_value(parameter)
                grid = np.geomspace(ref, max(low, ref / 8.0), args.points)
                d = [
                    evaluator.scan_duration_s(op, contexts[op.index], parameter, float(v))
                    for v in grid
                ]
                n_plans += len(d)
                key = f"{r.robot}/{op.operation_id}/{parameter}"
                survey[key] = {"settings": grid.tolist(), "durations_s": d}
                for k in range(1, len(d)):
                    if d[k] < d[k - 1] * (1.0 - args.tolerance):
                        steps.append(
                            (d[k] / d[k - 1] - 1.0, key, grid[k - 1], grid[k], d[k - 1], d[k])
                        )
                        print(
                            f"{key}: {grid[k - 1]:.4g} -> {grid[k]:.4g} plans {d[k - 1]:.4f} -> "
                            f"{d[k]:.4f} s ({100 * (d[k] / d[k - 1] - 1):+.2f} %)",
                            flush=True,
                        )
    worst = min((s[0] for s in steps), default=0.0)
    print(
        f"{len(steps)} steps where a slower setting plans faster by more than "
        f"{100 * args.tolerance:g} %, of {n_plans} plans ({len(survey)} sweeps); the largest "
        f"{100 * worst:+.2f} %"
    )
    if args.json:
        from robots.provenance import atomic_output, provenance

        record = {
            "provenance": provenance(
                command="python scripts/check_monotone.py " + " ".join(sys.argv[1:]),
                station=str(args.station),
                tolerance=args.tolerance,
            ),
            "sweeps": survey,
        }
        with atomic_output(args.json) as tmp:
            tmp.write_text(json.dumps(record, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
