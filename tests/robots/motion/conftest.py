"""Fixtures shared by the motion tests: the IRB 6640 and its kinematics, loaded once per module."""

from __future__ import annotations

import pytest

from robots import load_robot
from robots.model.kinematics import build_kinematics


@pytest.fixture(scope="module")
def robot():
    return load_robot("irb6640")


@pytest.fixture(scope="module")
def kin(robot):
    return build_kinematics(robot)
