"""Benchmark of the online controller (Paper D): one warm re-solve (goal ≤ 50 ms) and 10⁴
controlled cycles (goal ≤ 5 min on 2 cores).

The station: Station A (assets/stations/station_a, 4 IRB 6640, 90 operations, 4 zones) with
the signature library given by ``--library`` (made once with
``esig signatures assets/stations/station_a/r*.mod --robot irb6640 -o lib.h5``; the shipped
station has none), welds E_i ~ U(1.25, 1.55) s with d_i = 0 (thesis §4.2, as
scripts/bench_montecarlo.py) and moves E_i ~ N(0, (0.05·d̲_i)²)
(:func:`stations.apps.paper_d.with_stochastic_moves`). Without ``--library`` it runs on the
Paper-D station B1-D (B1 of Paper B with stochastic moves, 80 operations) and says so.
Deadline t_d,0 + 1 s, γ = 0.99.

Part 1 runs ``--probe`` cycles with re-solves at every completion and every t_d/16 and prints
the wall time of the warm re-solves (median, 95 %, max) and the ratio median/goal. Part 2
times ``--cycles`` cycles at ``--n-opt`` re-solves per cycle on ``--workers`` processes and
prints the ratio time/goal.

    .venv/bin/python scripts/bench_online.py [--library lib.h5] [--cycles 10000] [--n-opt 4]
"""

from __future__ import annotations

import argparse
import dataclasses
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from robots.assets import ASSETS_DIR
from stations.apps.paper_b import initial_deadline_s
from stations.apps.paper_d import paper_d_station, with_stochastic_moves
from stations.model.graph import graph_of
from stations.model.stochastic import UniformDuration
from stations.online.controller import OnlineTimer, default_zone_orders
from stations.online.simulator import TimerSettings, draw_deviations_s, run_cycles, simulate_cycle

RESOLVE_GOAL_S = 0.050
CYCLES_GOAL_S = 300.0
GAMMA = 0.99
WELD = UniformDuration(1.25, 1.55)  # thesis §4.2


def station_a(library: Path):
    from stations.rapid_io.build import load_rapid_station

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "station_a"
        shutil.copytree(ASSETS_DIR / "stations" / "station_a", folder)
        station = load_rapid_station(folder, library=library).station
    ops = tuple(
        dataclasses.replace(op, d_min_s=0.0, stochastic=WELD) if op.kind == "process" else op
        for op in station.operations
    )
    return with_stochastic_moves(dataclasses.replace(station, operations=ops))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--library", type=Path, help="signature library of Station A (HDF5)")
    parser.add_argument("--cycles", type=int, default=10_000)
    parser.add_argument("--n-opt", type=int, default=4)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--probe", type=int, default=5, help="cycles of part 1")
    args = parser.parse_args()
    t0 = time.perf_counter()
    if args.library:
        station = station_a(args.library)
        what = f"Station A with {args.library}"
    else:
        station = paper_d_station()
        what = "B1-D (no --library given: not Station A)"
    t_d = initial_deadline_s(station, 100_000, 0) + 1.0
    station = station.with_deadline(t_d)
    orders = default_zone_orders(station)
    timed = sum(op.is_timed for op in station.operations)
    print(
        f"{what}: {len(station.operations)} operations ({timed} timed), "
        f"t_d = {t_d:.3f} s, gamma = {GAMMA} (setup {time.perf_counter() - t0:.0f} s)"
    )

    t1 = time.perf_counter()
    timer = OnlineTimer(station, GAMMA, zone_orders=orders, n_opt=16, trigger="both")
    print(
        f"build + cold plan at t = 0: {time.perf_counter() - t1:.2f} s "
        f"(cold IPOPT {1e3 * timer.initial_solution.solve_time_s:.0f} ms, "
        f"{timer.initial_solution.iterations} iterations)"
    )
    graph = graph_of(station, orders)
    times, iters, failed = [], [], 0
    for row in draw_deviations_s(station, args.probe, seed=1):
        simulate_cycle(station, graph, row, timer)
        for r in timer.records:
            if r.status != "nothing_to_time":
                times.append(r.solve_time_s)
                iters.append(r.iterations)
                failed += not r.success
    t = np.array(times)
    print(
        f"warm re-solve over {t.size} re-solves: median {1e3 * np.median(t):.1f} ms, "
        f"95 % {1e3 * np.quantile(t, 0.95):.1f} ms, max {1e3 * t.max():.1f} ms, "
        f"{np.median(iters):.0f} IPOPT iterations (median), {failed} over the budget; "
        f"goal {1e3 * RESOLVE_GOAL_S:.0f} ms; "
        f"ratio median/goal = {np.median(t) / RESOLVE_GOAL_S:.2f}"
    )

    settings = TimerSettings(GAMMA, orders, t_d, args.n_opt, "interval", RESOLVE_GOAL_S)
    t2 = time.perf_counter()
    batch = run_cycles(
        station, settings, draw_deviations_s(station, args.cycles, seed=2), args.workers
    )
    elapsed = time.perf_counter() - t2
    s = batch.summary(t_d, station.energy_j({}))
    print(
        f"{args.cycles} cycles at n_opt = {args.n_opt} on {args.workers} processes: "
        f"{elapsed:.1f} s "
        f"({s['resolves_per_cycle']:.0f} re-solves per cycle, mean "
        f"{1e3 * (s['mean_solve_time_s'] or 0):.1f} ms, {s['failed_resolves']} kept the plan); "
        f"goal {CYCLES_GOAL_S:.0f} s; ratio time/goal = {elapsed / CYCLES_GOAL_S:.2f}\n"
        f"P(T <= t_d) = {s['p_meet']:.4f} "
        f"(Wilson 95 % {s['p_meet_lower']:.4f}-{s['p_meet_upper']:.4f}), "
        f"relative energy {s['relative_energy']:.4f}"
    )


if __name__ == "__main__":
    main()
