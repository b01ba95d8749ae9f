"""Shared fixtures: a seeded random generator, so every test is reproducible; and the
Hypothesis profiles of the property tests.

Hypothesis runs derandomised (its examples follow from the test's code alone, like a seeded
generator) and keeps no example database on disk. ``default`` bounds the examples so the test
command stays in budget; ``deep`` (tests/bad_inputs/properties.py ``PROFILES``: the same tests
marked slow) tries many more.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "default",
    max_examples=40,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.register_profile("deep", parent=settings.get_profile("default"), max_examples=1500)
settings.load_profile("default")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20221208)
