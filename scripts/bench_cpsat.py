"""Benchmark of the exact minimum-makespan solvers on OR-Library job shops, in one run.

Prints per instance the proven optimum, what CP-SAT (``makespan-cpsat``), the hand-written
branch and bound and method ``makespan`` (the branch and bound for a second, then CP-SAT:
:func:`stations.optimize.cpsat.solve_minimum_makespan`) reach within their limits, their bounds
and wall times, and the goals of issue 18: ft10 proven in ≤ 10 s, la16–la20 in ≤ 30 s each
(2 cores). Instances and optima: :mod:`stations.instances.orlib` and
:mod:`stations.instances.jobshop` (OR-Library).

Run: python scripts/bench_cpsat.py [--limit S] [--bnb-limit S] [--only ft10,la16]
"""

from __future__ import annotations

import argparse
import time

from stations.instances.jobshop import KNOWN_OPTIMA, jobshop_station, parse_jobshop
from stations.instances.orlib import ORLIB_OPTIMA
from stations.optimize.cpsat import solve_makespan_cpsat, solve_minimum_makespan
from stations.optimize.makespan import solve_makespan

GOALS_S = {"ft10": 10.0, "la16": 30.0, "la17": 30.0, "la18": 30.0, "la19": 30.0, "la20": 30.0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=float, default=120.0, help="CP-SAT time limit [s]")
    parser.add_argument("--bnb-limit", type=float, default=60.0, help="B&B time limit [s]")
    parser.add_argument("--only", help="comma-separated instance names")
    args = parser.parse_args()
    cases = [c for c in KNOWN_OPTIMA + ORLIB_OPTIMA if c[0] != "rand8x8"]
    if args.only:
        wanted = set(args.only.split(","))
        cases = [c for c in cases if c[0] in wanted]
    print(
        f"{'instance':<8} {'optimum':>7} | {'CP-SAT':>7} {'bound':>7} {'status':>8} "
        f"{'time [s]':>8} {'goal [s]':>8} | {'B&B':>7} {'bound':>7} {'status':>8} {'time [s]':>8} "
        f"| {'makespan':>8} {'status':>8} {'time [s]':>8}"
    )
    for name, text, optimum in cases:
        station = jobshop_station(parse_jobshop(text), name)
        t0 = time.perf_counter()
        cp = solve_makespan_cpsat(station, time_limit_s=args.limit)
        t_cp = time.perf_counter() - t0
        t0 = time.perf_counter()
        bb = solve_makespan(station, time_limit_s=args.bnb_limit)
        t_bb = time.perf_counter() - t0
        t0 = time.perf_counter()
        pf = solve_minimum_makespan(station, time_limit_s=args.limit)
        t_pf = time.perf_counter() - t0
        goal = GOALS_S.get(name)
        verdict = (
            ""
            if goal is None
            else ("  ok" if cp.status == "optimal" and t_cp <= goal else "  MISSED")
        )
        print(
            f"{name:<8} {optimum:>7} | {cp.objective:>7.0f} {cp.bound:>7.0f} {cp.status:>8} "
            f"{t_cp:>8.2f} {goal if goal else '-':>8} | {bb.objective:>7.0f} {bb.bound:>7.0f} "
            f"{bb.status:>8} {t_bb:>8.2f} | {pf.objective:>8.0f} {pf.status:>8} {t_pf:>8.2f}"
            f"{verdict}",
            flush=True,
        )


if __name__ == "__main__":
    main()
