"""``esig experiment paper-b|paper-c|paper-d|paper-e``: the experiments of thesis §4.2 (Paper B),
§4.3 (Paper C) and §5.3 (Papers D and E).

paper-b runs :func:`stations.apps.paper_b.run_paper_b` on assets/stations/station_b1..b3.json and
writes to DIR: ``paper_b.json`` (table, settings, provenance), ``paper_b.txt`` (the printed
table) and ``<station>_experiment.png`` (Fig. 4.6 a/b) per station.

paper-c runs :func:`stations.apps.paper_c.run_paper_c` on the stand-in lines of assets/lines/
and writes ``report.json`` (Table 4.2 per station model, per-station energies, the bands),
``paper_c.txt``, ``cycle_time_<model>.png`` and ``station_energy.png``; Station A's signature
library is built in DIR (or taken from ``--library``) and reused by the next run.

paper-d runs :func:`stations.apps.paper_d.run_paper_d` and writes ``report.json`` (runs,
variance scan, settings, provenance), ``paper_d.txt`` and three plots (Fig. 5.2, online gain
against variance, makespan variance against n_opt). Progress goes to stderr.

paper-e runs :func:`stations.apps.paper_e.run_paper_e` on the kitting cell (assets/kitting) and
writes ``report.json``, ``paper_e.txt``, ``energy_per_operation.png`` (Fig. 5.3) and
``energy_function.png`` (Fig. 5.4).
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
HELP = (
    "Reproduce an experiment of the thesis: paper-b (§4.2, stochastic stations B1-B3), "
    "paper-c (§4.3, a ten-station production line), paper-d (§5.3, online re-optimisation), "
    "paper-e (§5.3, flexible kitting)."
)

EXPERIMENTS = ("paper-b", "paper-c", "paper-d", "paper-e")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "name",
        choices=EXPERIMENTS,
        help="paper-b: thesis §4.2 / Fig. 4.6; paper-c: §4.3 / Table 4.2; paper-d: §5.3 / "
        "Fig. 5.2; paper-e: Fig. 5.3-5.4",
    )
    parser.add_argument(
        "-o",
        "--out",
        metavar="DIR",
        help="output folder (created; default paper_b_out, paper_c_out, paper_d_out or "
        "paper_e_out)",
    )
    parser.add_argument(
        "--orders",
        type=int,
        default=None,
        metavar="N",
        help="paper-e: orders per repetition (default 500, thesis L519)",
    )
    parser.add_argument(
        "--repetitions",
        type=int,
        default=None,
        metavar="R",
        help="paper-e: repetitions (default 5, thesis L519)",
    )
    parser.add_argument(
        "--cycles",
        type=int,
        default=200,
        metavar="K",
        help="paper-d: simulated cycles per setting (default 200)",
    )
    parser.add_argument(
        "--workers", type=int, default=2, help="paper-d: processes for the cycles (default 2)"
    )
    parser.add_argument(
        "--n-opt",
        nargs="+",
        metavar="N",
        help="paper-d: re-solves per cycle, integers >= 1 or 'completion' "
        "(default 1 2 4 8 16 completion)",
    )
    parser.add_argument(
        "--gammas", type=float, nargs="+", metavar="G", help="paper-d: gamma values (0.95 0.99)"
    )
    parser.add_argument(
        "--variance-scales",
        type=float,
        nargs="+",
        metavar="X",
        help="paper-d: scales on Var[E_i] of the gain scan (0.25 0.5 1 2 4)",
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
        help="station files instead of assets/stations/station_b1..b3.json",
    )
    parser.add_argument(
        "--models",
        nargs="+",
        choices=("A", "B"),
        help="paper-c: station models (default A B)",
    )
    parser.add_argument(
        "--library",
        metavar="LIB",
        help="paper-c: Station A's signature library (default: built in DIR, reused)",
    )


def run(args: argparse.Namespace) -> int:
    if args.name == "paper-d":
        return run_paper_d_command(args)
    if args.name == "paper-c":
        return run_paper_c_command(args)
    if args.name == "paper-e":
        return run_paper_e_command(args)
    if args.orders is not None or args.repetitions is not None:
        raise CommandLineError("--orders, --repetitions: only for paper-e")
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
    out = Path(args.out or "paper_b_out")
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


def run_paper_d_command(args: argparse.Namespace) -> int:
    """``esig experiment paper-d``: §5.3 / Fig. 5.2 on the Paper-D station."""
    if args.orders is not None or args.repetitions is not None:
        raise CommandLineError("--orders, --repetitions: only for paper-e")
    if args.cycles < 2:
        raise CommandLineError(f"--cycles: {args.cycles} (need >= 2 for a variance)")
    if args.workers < 1:
        raise CommandLineError(f"--workers: {args.workers} (need >= 1)")
    unused = [f"--{k}" for k in ("offsets", "methods") if getattr(args, k)]
    if unused:
        raise CommandLineError(f"{unused[0]}: only for paper-b")
    from stations.apps.paper_d import (
        DEFAULT_GAMMAS,
        DEFAULT_N_OPT,
        DEFAULT_VARIANCE_SCALES,
        check_shape,
        format_report,
        run_paper_d,
    )
    from stations.formats.station_file import load_station

    n_opts = DEFAULT_N_OPT if args.n_opt is None else [_n_opt(v) for v in args.n_opt]
    gammas = DEFAULT_GAMMAS if args.gammas is None else args.gammas
    bad = [g for g in gammas if not 0.0 < g < 1.0]
    if bad:
        raise CommandLineError(f"--gammas: {bad[0]} (need 0 < gamma < 1)")
    scales = DEFAULT_VARIANCE_SCALES if args.variance_scales is None else args.variance_scales
    bad = [x for x in scales if not (math.isfinite(x) and x >= 0)]
    if bad:
        raise CommandLineError(f"--variance-scales: {bad[0]} (need finite values >= 0)")
    if args.stations and len(args.stations) != 1:
        raise CommandLineError(f"--stations: {len(args.stations)} files (paper-d takes one)")
    station = load_station(Path(args.stations[0])) if args.stations else None
    out = Path(args.out or "paper_d_out")
    report = run_paper_d(
        cycles=args.cycles,
        n_opts=n_opts,
        gammas=gammas,
        variance_scales=scales,
        seed=args.seed,
        workers=args.workers,
        station=station,
        progress=lambda msg: print(msg, file=sys.stderr, flush=True),
    )
    out.mkdir(parents=True, exist_ok=True)
    shape = check_shape(report, report["scan_gamma"])
    report["shape"] = shape.__dict__
    text = format_report(report)
    print(text)
    record = {
        **report,
        "provenance": provenance(seed=args.seed, command="esig experiment paper-d"),
    }
    with atomic_output(out / "report.json") as tmp:
        tmp.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    with atomic_output(out / "paper_d.txt") as tmp:
        tmp.write_text(text + "\n", encoding="utf-8")
    from stations.plots.online import (  # matplotlib only here
        plot_energy_probability,
        plot_makespan_variance,
        plot_variance_gain,
    )

    for png in (
        plot_energy_probability(report, out / "energy_probability.png"),
        plot_variance_gain(report, out / "gain_variance.png"),
        plot_makespan_variance(report, out / "makespan_variance.png"),
    ):
        print(f"plot: {png}", file=sys.stderr)
    print(f"report: {out / 'report.json'}", file=sys.stderr)
    return 0


def run_paper_c_command(args: argparse.Namespace) -> int:
    """``esig experiment paper-c``: §4.3 / Table 4.2 and Fig. 4.8 on the stand-in lines."""
    unused = [f"--{k}" for k in ("offsets", "methods", "stations", "n_opt") if getattr(args, k)]
    if unused:
        raise CommandLineError(f"{unused[0]}: not for paper-c")
    if args.mc < 2:
        raise CommandLineError(f"--mc: {args.mc} (need >= 2 cycles for a variance)")
    if args.workers < 1:
        raise CommandLineError(f"--workers: {args.workers} (need >= 1)")
    out = Path(args.out or "paper_c_out")
    library = Path(args.library) if args.library else None
    check_outputs([], [library] if library else [], folders=[("-o", out)])
    from stations.apps.paper_c import (
        format_report,
        paper_c_lines,
        run_paper_c,
        station_a_library,
    )

    models = tuple(args.models or ("A", "B"))
    say = lambda msg: print(msg, file=sys.stderr, flush=True)  # noqa: E731
    if library is None and "A" in models:
        out.mkdir(parents=True, exist_ok=True)
        library = station_a_library(out, workers=args.workers, progress=say)
    lines = paper_c_lines(library, models)
    report, results = run_paper_c(lines, n_cycles=args.mc, seed=args.seed, progress=say)
    out.mkdir(parents=True, exist_ok=True)
    text = format_report(report)
    print(text)
    record = {
        **report,
        "provenance": provenance(
            seed=args.seed,
            command="esig experiment paper-c",
            lines={m: str(line.name) for m, line in lines.items()},
            library=str(library) if library else None,
        ),
    }
    with atomic_output(out / "report.json") as tmp:
        tmp.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    with atomic_output(out / "paper_c.txt") as tmp:
        tmp.write_text(text + "\n", encoding="utf-8")
    from stations.plots.line import plot_cycle_histograms, plot_station_energy  # matplotlib

    for m, res in results.items():
        png = plot_cycle_histograms(
            res, out / f"cycle_time_{m.lower()}.png", f"station model {m}: cycle time per policy"
        )
        print(f"plot: {png}", file=sys.stderr)
    print(f"plot: {plot_station_energy(results, out / 'station_energy.png')}", file=sys.stderr)
    print(f"report: {out / 'report.json'}", file=sys.stderr)
    return 0


def _n_opt(value: str) -> int | None:
    if value == "completion":
        return None
    try:
        n = int(value)
    except ValueError:
        n = 0
    if n < 1:
        raise CommandLineError(f"--n-opt: {value!r} (need an integer >= 1 or 'completion')")
    return n


def run_paper_e_command(args: argparse.Namespace) -> int:
    """``esig experiment paper-e``: Fig. 5.3 and 5.4 on the kitting cell."""
    from stations.apps.paper_e import DEFAULT_ORDERS, DEFAULT_REPETITIONS

    orders = DEFAULT_ORDERS if args.orders is None else args.orders
    repetitions = DEFAULT_REPETITIONS if args.repetitions is None else args.repetitions
    if orders < 1:
        raise CommandLineError(f"--orders: {orders} (need >= 1)")
    if repetitions < 1:
        raise CommandLineError(f"--repetitions: {repetitions} (need >= 1)")
    if args.workers < 1:
        raise CommandLineError(f"--workers: {args.workers} (need >= 1)")
    unused = [
        f"--{k}"
        for k in ("offsets", "methods", "stations", "n_opt", "gammas", "variance_scales")
        if getattr(args, k)
    ]
    if unused:
        raise CommandLineError(f"{unused[0].replace('_', '-')}: not for paper-e")
    check_outputs([], [], folders=[("-o", args.out)])
    from stations.apps.paper_e import format_report, run_paper_e

    out = Path(args.out or "paper_e_out")
    report = run_paper_e(
        orders=orders,
        repetitions=repetitions,
        seed=args.seed,
        workers=args.workers,
        progress=lambda msg: print(msg, file=sys.stderr, flush=True),
    )
    out.mkdir(parents=True, exist_ok=True)
    text = format_report(report)
    print(text)
    record = {**report, "provenance": provenance(seed=args.seed, command="esig experiment paper-e")}
    with atomic_output(out / "report.json") as tmp:
        tmp.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    with atomic_output(out / "paper_e.txt") as tmp:
        tmp.write_text(text + "\n", encoding="utf-8")
    from stations.plots.kitting import (
        plot_energy_function,
        plot_energy_per_operation,
    )  # matplotlib only here

    for png in (
        plot_energy_per_operation(report, out / "energy_per_operation.png"),
        plot_energy_function(report, out / "energy_function.png"),
    ):
        print(f"plot: {png}", file=sys.stderr)
    print(f"report: {out / 'report.json'}", file=sys.stderr)
    return 0
