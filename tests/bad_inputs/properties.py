"""Shared pieces of the property tests: the profile parametrisation and the one-line rule."""

from __future__ import annotations

import pytest
from hypothesis import settings

#: A property test runs under the ``default`` profile in the test command and under ``deep``
#: with ``-m slow`` (profiles in tests/conftest.py).
PROFILES = pytest.mark.parametrize(
    "profile", ["default", pytest.param("deep", marks=pytest.mark.slow)]
)


def run_with_profile(profile: str, test) -> None:
    """Run a ``@given`` test under the named Hypothesis profile."""
    settings(settings.get_profile(profile))(test)()


def assert_one_line(error: Exception, prefix: str) -> None:
    """An esig error: one line, starting with the file it is about."""
    message = str(error)
    assert "\n" not in message and "\r" not in message, repr(message)
    assert message.startswith(prefix), message
