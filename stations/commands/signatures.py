"""``esig signatures``: energy signatures of every move operation of RAPID programs, as a library.

Thin: parses arguments and prints; the work is :func:`sigfit.batch.run_batch`.
"""

from __future__ import annotations

import json
import math
import sys

from robots.provenance import check_outputs
from sigfit.errors import SweepError
from stations.arguments import names, positive_int, seed

NAME = "signatures"
HELP = (
    "sweep a motion parameter of every move operation, fit g(d) = psi1*exp(psi2*d) + "
    "psi3*exp(psi4*d), write an HDF5 signature library (resumable)"
)

_PARAMS = ("v_tcp", "v_ori", "acc", "ramp")


def add_arguments(parser) -> None:
    parser.add_argument("programs", nargs="*", metavar="PROGRAM.mod", help="RAPID modules")
    parser.add_argument(
        "--robot",
        help="robot name (esig robots lists them) or robot folder; 'synthetic' is an analytic "
        "stand-in for testing",
    )
    parser.add_argument("--tool", default=None, help="tool name (default: the robot's default)")
    parser.add_argument("-o", "--output", help="library file to write (HDF5)")
    parser.add_argument(
        "--param",
        default="v_tcp",
        metavar="P[,P...]",
        help="motion parameters to sweep, comma separated, of "
        f"{', '.join(_PARAMS)} (default v_tcp; all = the four of paper A); with two or more, "
        "each operation also gets an envelope signature (the cheapest parameter per duration) "
        "and their comparison is printed",
    )
    parser.add_argument("--points", type=positive_int, default=12, help="sweep points (default 12)")
    parser.add_argument(
        "--span",
        type=float,
        default=2.5,
        help="slowest point at about SPAN x the fastest duration (default 2.5)",
    )
    parser.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help="parallel workers (default: CPU count; 1 = in-process)",
    )
    parser.add_argument("--seed", type=seed, default=0, help="master seed (default 0)")
    parser.add_argument(
        "--dataset",
        default="simulated",
        help="data set the curves are fitted on (default simulated)",
    )
    parser.add_argument(
        "--datasets",
        default="simulated,torque_based,measured",
        help="data sets to run, comma separated (default all three)",
    )
    parser.add_argument(
        "--slowdowns",
        default="1.25,1.5",
        help="slow-downs for the --param all comparison (default 1.25,1.5)",
    )
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask scheduler (needs the extra: pip install 'esig[dask]')",
    )
    group.add_argument("--dask", action="store_true", help="run on a local Dask cluster")
    parser.add_argument(
        "--json",
        action="store_true",
        help="print the signature table as JSON on stdout instead of text",
    )
    parser.add_argument("--plots", metavar="DIR", help="also write one PNG per signature")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument(
        "--measured",
        nargs="+",
        metavar="LOG",
        help="fit from a plant's power logs of PROGRAM.mod instead of simulated sweeps: one CSV "
        "per speed setting (sigfit/LOG_FORMAT.md), at least four",
    )
    parser.add_argument(
        "--export-json",
        nargs=2,
        metavar=("LIB.h5", "OUT.json"),
        help="only export an existing library's table as JSON",
    )


def parse_parameters(text: str) -> tuple[str, ...]:
    """``--param``: ``all`` or a comma-separated list of parameters.

    Raises:
        SweepError: an unknown or repeated name (the message lists the allowed ones).
    """
    if text.strip() == "all":
        return _PARAMS
    names = tuple(p.strip() for p in text.split(","))
    bad = [p for p in names if p not in _PARAMS]
    if bad or not names or len(set(names)) != len(names):
        raise SweepError(
            f"--param {text!r}: {', '.join(bad) or 'repeated or empty'}; "
            f"allowed a comma-separated list of {', '.join(_PARAMS)}, or all"
        )
    return names


def _evaluator(args, datasets):
    if args.robot == "synthetic":
        from sigfit.synthetic import SyntheticEvaluator

        return SyntheticEvaluator(datasets=datasets)
    from sigfit.pipeline import PipelineEvaluator

    return PipelineEvaluator(
        args.robot, tool=args.tool, datasets=datasets, true_robot_seed=args.seed
    )


def _print_table(library, out) -> None:
    import numpy as np

    print(
        f"{'robot':<10} {'operation':<18} {'param':<6} {'pts':>3} {'d_min/s':>8} {'d_max/s':>8} "
        f"{'E(d_min)/J':>10} {'E_min/J':>9} {'R2':>7} {'max rel':>7} {'P(d_min)/W':>10} "
        f"{'P R2':>6}  psi1 [J], psi2 [1/s], "
        "psi3 [J], psi4 [1/s]",
        file=out,
    )
    for s in library:
        grid = np.linspace(s.d_min_s, s.d_max_s, 200)
        flag = "" if s.quality == "good" else "  POOR FIT"
        peak = s.peak_power  # p̂(d), sigfit/peak.py; None in a library made before peaks
        peak_cols = f"{'-':>10} {'-':>6}"
        if peak is not None:
            peak_cols = f"{float(peak.power_w(s.d_min_s)):10.1f} {peak.r2:6.3f}"
            flag += "" if peak.quality == "good" else "  POOR PEAK FIT"
        print(
            f"{s.robot:<10} {s.operation_id:<18} {s.parameter:<6} {s.sweep.n_points:3d} "
            f"{s.d_min_s:8.3f} {s.d_max_s:8.3f} {float(s.energy_j(s.d_min_s)):10.1f} "
            f"{float(np.min(s.energy_j(grid))):9.1f} {s.r2:7.4f} {100 * s.max_rel_error:6.2f}% "
            f"{peak_cols}  " + ", ".join(f"{p:.5g}" for p in s.psi) + flag,
            file=out,
        )
    for n in library.notes:
        print(
            f"{n.robot:<10} {n.operation_id:<18} {n.parameter:<6} no signature: {n.message}",
            file=out,
        )


def run(args) -> int:
    from sigfit.library import SignatureLibrary

    if args.export_json:
        lib_path, out_path = args.export_json
        check_outputs([("--export-json", out_path)], [lib_path])
        SignatureLibrary.load(lib_path).save_json(out_path)
        print(f"wrote {out_path}", file=sys.stderr)
        return 0
    if args.measured:
        return _run_measured(args)
    if not args.programs or not args.robot or not args.output:
        raise SweepError(
            "esig signatures needs PROGRAM.mod..., --robot NAME and -o LIB.h5 "
            "(or --export-json LIB.h5 OUT.json)"
        )
    from sigfit.batch import run_batch
    from sigfit.comparison import compare_parameters

    try:
        slowdowns = tuple(float(s) for s in args.slowdowns.split(","))
    except ValueError as e:
        raise SweepError(f"--slowdowns {args.slowdowns!r}: {e}") from e
    from robots.energy.record import DATASETS

    datasets = names(args.datasets, DATASETS, "--datasets", "data set")
    if args.dataset not in datasets:
        raise SweepError(
            f"--dataset: data set {args.dataset!r} is not among those run ({', '.join(datasets)})"
        )
    parameters = parse_parameters(args.param)
    if not all(math.isfinite(s) and s > 1.0 for s in slowdowns):
        raise SweepError(f"--slowdowns {args.slowdowns!r}: each must be a number > 1")
    check_outputs([("-o", args.output)], args.programs, folders=[("--plots", args.plots)])
    scheduler = "local" if args.dask else args.scheduler
    result = run_batch(
        args.programs,
        _evaluator(args, datasets),
        args.output,
        parameters=parameters,
        n_points=args.points,
        span=args.span,
        seed=args.seed,
        dataset=args.dataset,
        workers=args.workers,
        scheduler=scheduler,
        progress=None if args.quiet else sys.stderr,
    )
    for line in result.warnings:
        print(f"esig: warning: {line}", file=sys.stderr)
    if args.json:
        json.dump(result.library.to_json(), sys.stdout, indent=1, allow_nan=False)
        print()
    else:
        _print_table(result.library, sys.stdout)
        if len(parameters) > 1:
            print()
            print(compare_parameters(result.library, slowdowns).format())
    if args.plots:
        from stations.plots.signature import plot_library

        paths = plot_library(result.library, args.plots)
        print(f"wrote {len(paths)} plots to {args.plots}", file=sys.stderr)
    print(
        f"wrote {result.output}: {len(result.library)} signatures, {result.n_units} sweeps "
        f"({result.n_resumed} resumed) in {result.elapsed_s:.1f} s",
        file=sys.stderr,
    )
    return 0


def _run_measured(args) -> int:
    """``--measured LOG...``: the library of one program from its power logs."""
    from sigfit.measured import measured_library, read_power_log
    from sigfit.pipeline import PipelineEvaluator

    if len(args.programs) != 1 or not args.robot or not args.output:
        raise SweepError(
            "esig signatures --measured LOG... needs one PROGRAM.mod (the program the logs ran), "
            "--robot NAME and -o LIB.h5"
        )
    check_outputs([("-o", args.output)], [*args.programs, *args.measured])
    from sigfit.batch import load_program

    program = load_program(args.programs[0])
    logs = [read_power_log(path) for path in args.measured]
    evaluator = PipelineEvaluator(args.robot, tool=args.tool, datasets=("simulated",))
    library, _ = measured_library(program, logs, evaluator)
    library.save(args.output)
    if args.json:
        json.dump(library.to_json(), sys.stdout, indent=1, allow_nan=False)
        print()
    else:
        _print_table(library, sys.stdout)
    print(
        f"wrote {args.output}: {len(library)} signatures from {len(logs)} logs",
        file=sys.stderr,
    )
    return 0
