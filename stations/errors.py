"""Exceptions of the ``stations`` package."""

from __future__ import annotations


def field_name(key: object) -> str:
    """A field name read from a file, for a message: as written when it is a plain name,
    quoted (escapes shown) when it holds anything else, so that a message stays one line."""
    text = str(key)
    return text if text.isidentifier() else repr(text)


class StationsError(Exception):
    """Base of every error raised by :mod:`stations`."""


class StationFileError(StationsError):
    """A station file with a missing, unknown or out-of-range field."""


class InfeasibleError(StationsError):
    """An optimisation problem without a feasible point (e.g. a deadline below the minimum)."""


class CommandLineError(StationsError):
    """An ``esig`` option whose value argparse accepts but the command cannot use (a negative
    cycle count, a deadline that is not positive); reported as one line, exit code 2."""


class SolverSetupError(StationsError):
    """A built problem that does not fit the solve stage it was handed (a dual bound asked of
    a problem with binaries, a discrete mask that does not match the solver's variables)."""
