"""``esig online``: simulate station cycles with the online timing controller (Paper D).

Thin layer over :class:`stations.online.OnlineTimer` and
:func:`stations.online.simulator.run_cycles`: draws ``--cycles`` cycles of the station's
stochastic parts (seeded), runs each with the controller re-solving ``--n-opt`` times per
cycle (or after every completion), and reports energy, the makespan distribution and the
deadline misses (Wilson interval).
"""

from __future__ import annotations

import argparse
import json
import math

from stations.errors import CommandLineError

NAME = "online"
HELP = "Simulate cycles with the online re-optimising timing controller (Paper D)."

TRIGGER_CHOICES = ("interval", "completion", "both")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "station", metavar="STATION", help="station file (JSON) or a folder of RAPID modules"
    )
    parser.add_argument(
        "--n-opt",
        type=int,
        default=1,
        metavar="N",
        help="re-solves per cycle, every t_d/N seconds (default 1: the offline plan)",
    )
    parser.add_argument(
        "--trigger",
        choices=TRIGGER_CHOICES,
        default="interval",
        help="interval: every t_d/N (Paper D); completion: after every completion "
        "(Paper E); both (default interval)",
    )
    parser.add_argument("--cycles", type=int, default=1000, metavar="K", help="cycles (1000)")
    parser.add_argument("--gamma", type=float, metavar="G", help="gamma (default: the station's)")
    parser.add_argument("--deadline", type=float, metavar="S", help="t_d [s] (default: station's)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the cycles (default 0)")
    parser.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    parser.add_argument(
        "--budget",
        type=float,
        metavar="S",
        help="wall-time budget of one re-solve [s]; a slower solve keeps the plan (default: "
        "none, so that the numbers depend on the seed only; 0.05 emulates the cell)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _check(args: argparse.Namespace) -> None:
    if args.n_opt < 1:
        raise CommandLineError(f"--n-opt: {args.n_opt} (need >= 1)")
    if args.cycles < 1:
        raise CommandLineError(f"--cycles: {args.cycles} (need >= 1)")
    if args.workers < 1:
        raise CommandLineError(f"--workers: {args.workers} (need >= 1)")
    if args.gamma is not None and not 0.0 < args.gamma < 1.0:
        raise CommandLineError(f"--gamma: {args.gamma} (need 0 < gamma < 1)")
    if args.deadline is not None and not (math.isfinite(args.deadline) and args.deadline > 0):
        raise CommandLineError(f"--deadline: {args.deadline} s is not a positive number")
    if args.budget is not None and not (math.isfinite(args.budget) and args.budget > 0):
        raise CommandLineError(f"--budget: {args.budget} s is not a positive number")


def run(args: argparse.Namespace) -> int:
    _check(args)
    from robots.provenance import provenance
    from stations.commands.optimize import load_input
    from stations.online.controller import default_zone_orders
    from stations.online.simulator import TimerSettings, draw_deviations_s, run_cycles

    station = load_input(args.station)
    gamma = station.gamma if args.gamma is None else args.gamma
    if not 0.0 < gamma < 1.0:
        raise CommandLineError(f"--gamma: the station's gamma {gamma} (need 0 < gamma < 1)")
    deadline = station.deadline_s if args.deadline is None else args.deadline
    settings = TimerSettings(
        gamma, default_zone_orders(station), deadline, args.n_opt, args.trigger, args.budget
    )
    deviations = draw_deviations_s(station, args.cycles, args.seed)
    batch = run_cycles(station, settings, deviations, args.workers)
    fastest = station.energy_j({})
    out = {
        "station": station.name,
        "n_opt": args.n_opt,
        "trigger": args.trigger,
        "gamma": gamma,
        "deadline_s": deadline,
        "fastest_energy_j": fastest,
        **batch.summary(deadline, fastest),
        "provenance": provenance(seed=args.seed, command="esig online", station=args.station),
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    q = out["makespan_quantiles_s"]
    print(
        f"station {station.name}: {len(station.operations)} operations, t_d = {deadline:.3f} s, "
        f"gamma = {gamma}, {args.trigger} trigger, n_opt = {args.n_opt}, {args.cycles} cycles"
    )
    print(
        f"energy {out['energy_j'] / 1e3:.3f} kJ per cycle ({100 * out['relative_energy']:.2f} % "
        f"of {fastest / 1e3:.3f} kJ at d_min; plan at t = 0: "
        f"{out['initial_plan_energy_j'] / 1e3:.3f} kJ)"
    )
    print(
        f"makespan mean {out['makespan_mean_s']:.3f} s, variance "
        f"{out['makespan_variance_s2']:.4f} s^2, median {q['0.5']:.3f} s, 95 % {q['0.95']:.3f} s, "
        f"99 % {q['0.99']:.3f} s, max {out['makespan_max_s']:.3f} s"
    )
    print(
        f"deadline met in {out['cycles'] - out['deadline_misses']} of {out['cycles']} cycles: "
        f"P = {out['p_meet']:.4f} (Wilson 95 %: {out['p_meet_lower']:.4f}-"
        f"{out['p_meet_upper']:.4f})"
    )
    if out["mean_solve_time_s"] is not None:
        print(
            f"re-solves: {out['resolves_per_cycle']:.1f} per cycle, mean "
            f"{1e3 * out['mean_solve_time_s']:.1f} ms, max {1e3 * out['max_solve_time_s']:.1f} ms, "
            f"{out['failed_resolves']} kept the previous plan"
        )
    return 0
