"""What a sweep needs from a robot: plan a setting, then run it for energy (the point evaluator).

A sweep (:func:`sigfit.sweep_operation`) only talks to a :class:`PointEvaluator`:

1. ``prepare(program, operations)`` once per program (in a worker of the batch's pool, which
   then runs that program's sweeps first: :mod:`sigfit.pool`): one picklable context per
   operation (for the real robot: the joint configuration at the start stop point, each
   operation planned at the program's own settings from where the one before it ends);
2. ``scan_duration_s(operation, context, parameter, value)``: the duration only, as cheaply
   as the evaluator can (the real one plans at a coarse sample rate, ``scan_resolution_s``);
   used to place the sweep grid;
3. ``plan(operation, context, parameter, value)``: plan a sweep point for real;
4. ``run(planned, seed)``: the energy chain on a planned point, per data set.

:class:`sigfit.pipeline.PipelineEvaluator` is the real one (robots.motion + robots.energy.run);
:class:`sigfit.synthetic.SyntheticEvaluator` is an analytic stand-in, fast and exactly
reproducible, for tests of everything around the physics. Evaluators are frozen dataclasses
so they pickle to worker processes and hash into a batch's journal key.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from robots.rapid.program import Program
from sigfit.operation import Operation


@dataclass(frozen=True)
class PlannedPoint:
    """One planned sweep setting.

    Attributes:
        parameter: the swept parameter.
        value: its value [m/s, rad/s or %].
        duration_s: planned duration of the operation at this setting [s].
        handle: whatever ``run`` needs (a Trajectory for the real robot).
    """

    parameter: str
    value: float
    duration_s: float
    handle: object = None


@dataclass(frozen=True)
class PointEnergy:
    """What the energy chain gives for one planned point and one data set.

    Attributes:
        duration_s: the run's duration [s].
        energy_j: its energy [J].
        peak_power_w: its peak power, from the same trace [W] (NaN: the evaluator has none).
        standstill_power_w: the larger of the powers at the run's first and last sample, where
            the robot stands at its stop points [W] (NaN: none).
    """

    duration_s: float
    energy_j: float
    peak_power_w: float = float("nan")
    standstill_power_w: float = float("nan")


@runtime_checkable
class PointEvaluator(Protocol):
    """The robot behind a sweep; see the module docstring for the three stages."""

    def identity(self) -> dict:
        """JSON-able description that fixes every result (robot, model hash, data sets ...)."""
        ...

    @property
    def robot_name(self) -> str: ...

    @property
    def datasets(self) -> tuple[str, ...]: ...

    def prepare(
        self, program: Program, operations: tuple[Operation, ...]
    ) -> tuple[object, ...]: ...

    @property
    def scan_resolution_s(self) -> float:
        """Largest error of ``scan_duration_s`` (it rounds durations up to this) [s]."""
        ...

    def scan_duration_s(
        self, operation: Operation, context: object, parameter: str, value: float
    ) -> float: ...

    def plan(
        self, operation: Operation, context: object, parameter: str, value: float
    ) -> PlannedPoint: ...

    def run(self, planned: PlannedPoint, seed: int) -> dict[str, PointEnergy]: ...


def derive_seed(*parts: object) -> int:
    """A 32-bit seed from a master seed and a key, independent of execution order.

    ``derive_seed(master_seed, robot, operation_id, parameter)`` gives every unit of a batch
    its own seed; the same parts give the same seed in any process on any machine.
    """
    text = json.dumps([str(p) for p in parts], separators=(",", ":"))
    return int(hashlib.sha256(text.encode()).hexdigest()[:8], 16)
