"""``esig demo``: Station A, RAPID in → optimised RAPID out, and the before/after proof.

Thin layer over :func:`stations.apps.demo.run_demo`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from stations.arguments import positive_int, seed

NAME = "demo"
HELP = (
    "Station A end to end: signatures, station, mean optimum, optimised RAPID, runs "
    "before/after, report and plots."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "-o",
        "--out",
        default="esig-demo",
        metavar="DIR",
        help="output folder (default ./esig-demo)",
    )
    parser.add_argument(
        "--station",
        metavar="DIR",
        help="folder of RAPID modules with station.json (default: Station A, "
        "assets/stations/station_a)",
    )
    parser.add_argument(
        "--robots", nargs="+", metavar="NAME", help="run only these robots (a reduced station)"
    )
    parser.add_argument("--points", type=positive_int, default=6, help="signature sweep points (6)")
    parser.add_argument(
        "--param",
        default="v_tcp,acc",
        metavar="P[,P...]",
        help="swept motion parameters (default v_tcp,acc; all = v_tcp,v_ori,acc,ramp); each "
        "operation's signature is the envelope over them",
    )
    parser.add_argument("--workers", type=positive_int, default=None, help="sweep worker processes")
    parser.add_argument("--seed", type=seed, default=0, help="seed (default 0)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNGs")


def run(args: argparse.Namespace) -> int:
    from stations.apps.demo import STATION_A, DemoSettings, run_demo
    from stations.apps.demo_report import format_report
    from stations.commands.signatures import parse_parameters

    settings = DemoSettings(
        station_dir=Path(args.station) if args.station is not None else STATION_A,
        out_dir=Path(args.out),
        robots=tuple(args.robots) if args.robots else None,
        seed=args.seed,
        n_points=args.points,
        parameters=parse_parameters(args.param),
        workers=args.workers,
        plots=not args.no_plots,
    )
    report = run_demo(settings)
    print()
    print(format_report(report))
    return 0
