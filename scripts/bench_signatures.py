"""Benchmark: Station A's signature library as ``esig demo`` builds it, and with all data sets.

Prints, in one run:
- the wall time of the library the demo builds (stations.apps.demo._signatures: every move
  operation of the station's modules, v_tcp and AccSet acc swept, the demo's span, the fitted
  data set ``simulated`` only), ``--points`` points per parameter (default: the demo's own
  ``DemoSettings.n_points``, 6, so 12 per operation: issue 12's "12 points" read as the
  demo builds the library), ``--workers`` workers (2). Goal (issue 12): <= 20 s on 2 cores;
- beside it, the same library with all three data sets (simulated, torque_based, measured),
  what ``esig signatures`` builds by default;
- the CPU time of this process and its workers, and the load average before and after each
  run (other work on the cores slows every wall time; a load above the core count means the
  wall times are upper bounds, and CPU / 2 is what 2 idle cores would need at least).

Usage: python scripts/bench_signatures.py [--points N] [--workers 2] [--station DIR]
       [--fitted-only]
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _load() -> str:
    return ", ".join(f"{x:.1f}" for x in os.getloadavg())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--points", type=int, default=None, help="per parameter (default: the demo's, 6)"
    )
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--station", default=str(ROOT / "assets" / "stations" / "station_a"))
    parser.add_argument("--fitted-only", action="store_true", help="skip the three-set run")
    args = parser.parse_args()

    from robots.energy.record import DATASETS
    from sigfit import operations
    from sigfit.batch import run_batch
    from sigfit.pipeline import PipelineEvaluator
    from stations.apps.demo import DemoSettings
    from stations.rapid_io.build import parse_robot_programs
    from stations.rapid_io.description import load_station_description

    demo = DemoSettings()
    if args.points is None:
        args.points = demo.n_points
    description = load_station_description(args.station)
    robots_ops = parse_robot_programs(description)
    placements = {p.name: p for p in description.robots}
    by_model: dict[tuple[str, str | None], list] = {}
    for r in robots_ops:
        p = placements[r.robot]
        by_model.setdefault((p.model, p.tool), []).append(r.program)
    n_moves = sum(len(p.moves) for progs in by_model.values() for p in progs)
    n_ops = sum(len(operations(p)) for progs in by_model.values() for p in progs)
    print(
        f"station {description.name}: {len(robots_ops)} robots, {n_moves} moves, {n_ops} move "
        f"operations; parameters {', '.join(demo.parameters)}, {args.points} points each "
        f"({args.points * len(demo.parameters)} per operation; the demo's: {demo.n_points} "
        f"each), span {demo.span}; {args.workers} workers, "
        f"{os.cpu_count()} CPUs; load average {_load()}"
    )

    def children_cpu() -> float:
        r = resource.getrusage(resource.RUSAGE_CHILDREN)  # workers, once they are reaped
        return r.ru_utime + r.ru_stime

    def build(datasets: tuple[str, ...], folder: Path) -> tuple[float, float, int, int]:
        t0, c0 = time.perf_counter(), time.process_time() + children_cpu()
        n_sigs = n_poor = 0
        for (model, tool), programs in by_model.items():
            res = run_batch(
                programs,
                PipelineEvaluator(model, tool, datasets=datasets),
                folder / f"library_{len(datasets)}.h5",
                parameters=demo.parameters,
                n_points=args.points,
                span=demo.span,
                seed=demo.seed,
                dataset="simulated",
                workers=args.workers,
                progress=None,
            )
            n_sigs += len(res.library)
            n_poor += sum(s.quality == "poor" for s in res.library)
        cpu = time.process_time() + children_cpu() - c0
        return time.perf_counter() - t0, cpu, n_sigs, n_poor

    runs = [("fitted data set (simulated), as the demo", ("simulated",))]
    if not args.fitted_only:
        runs.append(("all three data sets", tuple(DATASETS)))
    wall = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, datasets in runs:
            w, cpu, n_sigs, n_poor = build(datasets, Path(tmp))
            wall[name] = w
            print(
                f"{name}: {w:.1f} s wall ({n_sigs} signatures, {n_poor} below their bar; "
                f"{cpu:.1f} s CPU in this process and its workers, i.e. >= {cpu / 2:.1f} s "
                f"on 2 idle cores), load average now {_load()}"
            )
    first = runs[0][0]
    line = f"library as the demo builds it: {wall[first]:.1f} s (goal <= 20 s on 2 cores)"
    if len(runs) > 1:
        line += f"; with all three data sets: {wall[runs[1][0]]:.1f} s"
    print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
