"""``esig experiment paper-b``: the stochastic-station experiment of thesis §4.2 (Paper B).

Runs :func:`stations.apps.paper_b.run_paper_b` on assets/stations/b1.json … b3.json and writes
to DIR: ``paper_b.json`` (table, settings, provenance), ``paper_b.txt`` (the printed table)
and ``<station>_experiment.png`` (Fig. 4.6 a/b) per station. Progress goes to stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from robots.provenance import atomic_output, check_outputs, provenance
from stations.arguments import seed
from stations.errors import CommandLineError

NAME = "experiment"
HELP = "Reproduce an experiment of the thesis: paper-b (§4.2, stochastic stations B1-B3)."

EXPERIMENTS = ("paper-b",)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", choices=EXPERIMENTS, help="paper-b: thesis §4.2 / Fig. 4.6")
    parser.add_argument(
        "-o",
        "--out",
        default="paper_b_out",
        metavar="DIR",
        help="output folder (created; default paper_b_out)",
    )
    parser.add_argument(
        "--mc",
        type=int,
        default=100_000,
        metavar="N",
        help="Monte Carlo cycles for t_d,0 and every check (default 100000)",
    )
    parser.add_argument("--seed", type=seed, default=0, help="seed of all simulations (default 0)")
    parser.add_argument(
        "--offsets",
        type=float,
        nargs="+",
        metavar="S",
        help="deadlines t_d - t_d,0 [s] (default: the series of Fig. 4.6, 0 to 4 s; "
        "stations.apps.paper_b.DEFAULT_DEADLINE_OFFSETS_S)",
    )
    parser.add_argument(
        "--methods",
        nargs="+",
        help="methods to run (default: mean and the chance-constrained methods of Fig. 4.6; "
        "stations.apps.paper_b.DEFAULT_METHODS)",
    )
    parser.add_argument(
        "--stations",
        nargs="+",
        metavar="JSON",
        help="station files instead of assets/stations/b1..b3.json",
    )


def run(args: argparse.Namespace) -> int:
    from stations.apps.paper_b import (
        DEFAULT_DEADLINE_OFFSETS_S,
        DEFAULT_METHODS,
        paper_b_station_paths,
        run_paper_b,
    )
    from stations.formats.station_file import load_station

    offsets = list(DEFAULT_DEADLINE_OFFSETS_S) if args.offsets is None else args.offsets
    methods = list(DEFAULT_METHODS) if args.methods is None else args.methods
    if args.mc <= 0:
        raise CommandLineError(f"--mc: {args.mc} (need > 0 cycles)")
    bad = [o for o in offsets if not math.isfinite(o) or o < 0]
    if bad:
        raise CommandLineError(f"--offsets: {bad[0]} s (need finite offsets >= 0)")
    paths = [Path(p) for p in args.stations] if args.stations else paper_b_station_paths()
    check_outputs([], paths, folders=[("-o", args.out)])
    stations = [load_station(p) for p in paths]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table = run_paper_b(
        stations,
        offsets,
        methods,
        mc_samples=args.mc,
        seed=args.seed,
        progress=lambda msg: print(msg, file=sys.stderr, flush=True),
    )
    text = table.format()
    print(text)
    lines = ["", "energy reduction at t_d = t_d,0:"]
    for method in methods:
        red = table.reduction_at_smallest_deadline(method)
        lines.append(
            f"  {method:16} "
            + ", ".join(
                f"{s} {'infeasible' if math.isnan(v) else f'{100 * v:.1f} %'}"
                for s, v in red.items()
            )
        )
    print("\n".join(lines))
    record = {
        **table.to_json_dict(),
        "provenance": provenance(
            seed=args.seed, command="esig experiment paper-b", stations=[str(p) for p in paths]
        ),
    }
    with atomic_output(out / "paper_b.json") as tmp:
        tmp.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    with atomic_output(out / "paper_b.txt") as tmp:
        tmp.write_text(text + "\n" + "\n".join(lines) + "\n", encoding="utf-8")
    from stations.plots.experiment import plot_experiment  # matplotlib only here

    for s in table.stations:
        png = plot_experiment(table, s.station, out / f"{s.station.lower()}_experiment.png")
        print(f"plot: {png}", file=sys.stderr)
    print(f"table: {out / 'paper_b.json'}", file=sys.stderr)
    return 0
