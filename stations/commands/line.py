"""``esig line optimize LINE.json``: energy-optimal timing of a production line (Paper C).

Thin layer over :func:`stations.line.optimize.optimise_line`: every station optimised under
its γ_z (even or energy split), the line simulated under policies 0, 1, 2 (default and
optimised) and the probability that a cycle meets the aim, by Monte Carlo.
"""

from __future__ import annotations

import argparse
import json
import sys

from stations.arguments import positive_int, seed
from stations.errors import CommandLineError
from stations.method_names import STOCHASTIC_METHODS

NAME = "line"
HELP = "Production lines (Paper C): optimise every station of a line and simulate its policies."

SPLIT_CHOICES = ("even", "energy")  # stations.line.optimize.SPLITS, without loading it
CLEANING_CHOICES = ("bounded", "normal")  # stations.line.optimize.CLEANING_MODELS, likewise


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("action", choices=("optimize",), help="optimize: the whole line")
    parser.add_argument("line", metavar="LINE", help="line file (JSON, stations/line/LINE_FILE.md)")
    parser.add_argument(
        "--policy",
        type=int,
        choices=(0, 1, 2),
        default=0,
        help="policy whose cycle time sets t_d: 0 t_d = t_aim; 1, 2: t_aim raised by what "
        "the policy gains on the default line (default 0)",
    )
    parser.add_argument(
        "--split", choices=SPLIT_CHOICES, default="even", help="gamma_z split (default even)"
    )
    parser.add_argument(
        "--method",
        choices=STOCHASTIC_METHODS,
        default="makespan+normal",
        help="Chapter 3 method of every station (default makespan+normal)",
    )
    parser.add_argument(
        "--cleaning",
        choices=CLEANING_CHOICES,
        default="bounded",
        help="how tool-cleaning jumps enter each station's chance constraint: bounded keeps "
        "every gamma_z; normal is the thesis's normal approximation (default bounded)",
    )
    parser.add_argument(
        "--cycles", type=positive_int, default=100_000, metavar="K", help="simulated cycles"
    )
    parser.add_argument("--seed", type=seed, default=0, help="seed of every simulation (0)")
    parser.add_argument(
        "--outer", action="store_true", help="simulate the line's outer disturbances T^outer"
    )
    parser.add_argument(
        "--library",
        metavar="LIB",
        help="signature library (HDF5) for stations given as RAPID folders",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    if args.cycles < 2:
        raise CommandLineError(f"--cycles: {args.cycles} (need >= 2 for a variance)")
    from robots.provenance import provenance
    from stations.line.line_file import load_line
    from stations.line.optimize import optimise_line

    line = load_line(args.line, library=args.library)
    result = optimise_line(
        line,
        policy=args.policy,
        split=args.split,
        method=args.method,
        n_cycles=args.cycles,
        seed=args.seed,
        include_outer=args.outer,
        cleaning=args.cleaning,
        progress=None if args.json else (lambda m: print(m, file=sys.stderr, flush=True)),
    )
    if args.json:
        record = {
            **result.to_json_dict(),
            "provenance": provenance(seed=args.seed, command="esig line optimize", line=args.line),
        }
        print(json.dumps(record, indent=2))
    else:
        print(result.format())
    return 0
