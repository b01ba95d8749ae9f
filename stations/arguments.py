"""Argument types of the ``esig`` command line, checked by argparse before any work.

Light on purpose (argparse only): :mod:`stations.cli` imports every subcommand, and they
import these types at module level. A value argparse refuses is one line on stderr and exit
code 2, like every other bad input (``stations.cli.OneLineParser``).
"""

from __future__ import annotations

import argparse
import math

from stations.errors import CommandLineError

#: The largest seed esig takes: seeds reach NumPy's ``SeedSequence`` and MuJoCo as 64-bit
#: integers, and HDF5 attributes store them as int64.
SEED_MAX = 2**63 - 1

#: The highest trajectory sample rate [Hz]; estimated: ten times the controllers' 1 kHz, and a
#: 60 s cycle is then 600 000 samples (about 0.2 GB of trajectory).
MAX_SAMPLE_RATE_HZ = 10_000.0


def _integer(text: str, noun: str = "an integer") -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {noun}") from None


def seed(text: str) -> int:
    """``--seed``: an integer in [0, 2**63 - 1]."""
    value = _integer(text, "an integer seed")
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"{value} is outside [0, 2**63 - 1]")
    return value


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = _number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text} is not > 0")
    return value


def nonnegative_float(text: str) -> float:
    """A finite number >= 0."""
    value = _number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text} is negative")
    return value


def sample_rate(text: str) -> float:
    """``--rate``: a sample rate in (0, MAX_SAMPLE_RATE_HZ] Hz."""
    value = positive_float(text)
    if value > MAX_SAMPLE_RATE_HZ:
        raise argparse.ArgumentTypeError(f"{text} Hz is above {MAX_SAMPLE_RATE_HZ:g} Hz")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1."""
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} is not >= 1")
    return value


def nonnegative_int(text: str) -> int:
    """An integer >= 0."""
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value} is negative")
    return value


def names(text: str, allowed: tuple[str, ...], option: str, noun: str) -> tuple[str, ...]:
    """A comma-separated list of distinct names out of ``allowed``, at least one.

    Raises:
        CommandLineError: an unknown, repeated or missing name; the message lists the allowed
            ones.
    """
    items = tuple(n.strip() for n in text.split(",") if n.strip())
    bad = [n for n in items if n not in allowed]
    if bad or not items or len(set(items)) != len(items):
        what = f"unknown {noun} {', '.join(map(repr, bad))}" if bad else "repeated or empty"
        raise CommandLineError(
            f"{option} {text!r}: {what}; allowed a comma-separated list of {', '.join(allowed)}"
        )
    return items
