"""The ``esig`` command line: thin argparse subcommands over library functions.

Each subcommand is a module in :mod:`stations.commands` with ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``. Errors of esig's packages become one line
on stderr and exit code 2, never a traceback.

The CLI is the edge of the packages: :func:`build_parser` imports every subcommand module,
so those import at module level only what loads nothing heavy (argparse, the error classes,
name lists such as :data:`stations.method_names.METHOD_NAMES`), and import the library
modules they run (MuJoCo, Pinocchio, CasADi, h5py, matplotlib behind them) inside
``run(args)``. ``esig --help`` thus starts in a fraction of a second.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

from robots.errors import RobotsError
from sigfit.errors import SigfitError
from stations import commands
from stations.errors import StationsError


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line on stderr and exit code 2, as esig's own
    errors are (argparse prints the usage first; ``esig COMMAND --help`` still shows it)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="esig", description="Robot programs to energy signatures and optimal station timing."
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def one_line(error: Exception) -> str:
    """The error's message on one line: a line break a file smuggled into it (a field name, a
    value) is shown escaped, as the readers' messages quote such values anyway."""
    return str(error).replace("\r", "\\r").replace("\n", "\\n")


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``esig`` with ``argv`` (default: ``sys.argv[1:]``) and return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args))
    except (RobotsError, SigfitError, StationsError) as e:
        print(f"esig: error: {one_line(e)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    except OSError as e:  # an output path that cannot be written, a file that vanished
        print(f"esig: error: {one_line(e)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("esig: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
