"""The real robot behind a sweep: robots.motion plans, robots.energy.run gives the energy per
data set.

Signature energy of an operation = the data set's ``energy_j`` over the planned slice, planned
from standstill at the operation's start stop point with ``weld_time_s = 0`` (the weld of a
closing SpotL is a process step, not part of the move; thesis §4.1 for the data sets).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import numpy as np

from robots.errors import RobotsError
from robots.memo import Memo
from robots.model.robot import cached_robot
from robots.rapid.program import Program
from sigfit.errors import SweepError
from sigfit.evaluator import PlannedPoint, PointEnergy
from sigfit.operation import Operation
from sigfit.operation import operations as operations_of

# The grid-placing scan needs durations only; the sampler's cost is per sample, and the
# planner rounds a duration up to whole samples, so 250 Hz costs a quarter of 1 kHz and errs by
# at most 4 ms (estimated: under 1 % of a 0.5 s spot-to-spot move).
_SCAN_RATE_HZ = 250.0


def _timeline(
    robot_name: str,
    tool: str | None,
    operation: Operation,
    context: tuple[float, ...],
    parameter: str,
    value: float,
):
    """(robot as loaded, kinematics, timeline, final state) of one operation at one setting,
    once per process (:func:`_planned`)."""
    instructions, settings = operation.with_parameter(parameter, value)
    key = (robot_name, tool, instructions, settings, context)
    if key in _REFERENCE.entries:
        return _REFERENCE.entries[key]
    try:
        return _planned(*key)
    except RobotsError as e:
        raise SweepError(f"{operation.describe()}: {parameter} = {value:.6g}: {e}") from e


#: The plans :meth:`PipelineEvaluator.prepare` makes (each operation at the program's own
#: settings, from where the one before it ends), by :func:`_planned`'s key: the first point of
#: both of the operation's sweeps, which a batch runs in the process that prepared the
#: program (:mod:`sigfit.pool`). Bounded to 96 plans (choice: a Station A program has ~15
#: operations, a worker prepares a few programs; ~0.5 MB a plan, measured with tracemalloc).
_REFERENCE = Memo(96)


@functools.lru_cache(maxsize=32)  # a sweep's scan has at most ~8 settings before its first point
def _planned(
    robot_name: str,
    tool: str | None,
    instructions: tuple,
    settings,
    context: tuple[float, ...],
):
    """The plan of ``_timeline``, keyed by what it is planned from: the scan plans a setting
    for its duration and the sweep plans the same setting again for energy (its first point
    is a scan point), and two parameters' settings can give the same code (the program's own
    AccSet value and a v_tcp cap that no move reaches), planned once. The timeline does not
    depend on the sample rate (``plan_instructions`` = this + ``sample_timeline``)."""
    from robots.motion.load import loaded_robot
    from robots.motion.planner import plan_timeline

    robot = loaded_robot(cached_robot(robot_name, tool), instructions)
    kin = _kinematics(robot)
    tl, state = plan_timeline(kin, robot, list(instructions), np.array(context), settings, 0.0)
    return robot, kin, tl, state


@functools.lru_cache(maxsize=8)
def _kinematics(robot):
    """``build_kinematics`` once per robot object (a loaded robot is itself built once,
    ``Robot.carrying``), so that what the planner memoises on it (the joint splines of
    :mod:`robots.motion.joint_path`) serves every setting of a sweep."""
    from robots.model.kinematics import build_kinematics

    return build_kinematics(robot)


@functools.lru_cache(maxsize=4)
def _deviations(name: str, tool: str | None, seed: int):
    from robots.energy.plant import PlantDeviations

    return PlantDeviations.sample(cached_robot(name, tool), seed)


@dataclass(frozen=True)
class PipelineEvaluator:
    """Point evaluator on a registered robot or a robot folder (``robots.load_robot``).

    Attributes:
        robot_ref: registry name (``"irb6640"``) or robot folder path, as ``load_robot``
            takes it; the library keys signatures by :attr:`robot_name`, the robot's name.
        tool: tool name, or None for the robot's default tool.
        datasets: data sets to run (thesis Table 4.1).
        sample_rate_hz: planner sample rate [Hz].
        true_robot_seed: seed of the true robot's deviations (``PlantDeviations.sample``),
            the same for every point: a sweep compares settings on one physical robot, so only
            the analyser noise may differ between points (it takes the point's seed).
    """

    robot_ref: str
    tool: str | None = None
    datasets: tuple[str, ...] = ("simulated", "torque_based", "measured")
    sample_rate_hz: float = 1000.0
    true_robot_seed: int = 0

    @property
    def robot(self):
        return cached_robot(self.robot_ref, self.tool)

    @property
    def _dc_side_only(self) -> bool:
        """Whether every data set is taken on the DC side: then a point needs neither the
        supply chain nor the TCP (``robots.energy.run.dc_side_run``), and is sampled and run
        without them."""
        from robots.energy.run import DC_SIDE_DATASETS

        return all(d in DC_SIDE_DATASETS for d in self.datasets)

    @property
    def robot_name(self) -> str:
        """The robot's name (registry name, or ``robot.toml``'s name for a folder)."""
        return self.robot.name

    def identity(self) -> dict:
        folder = {} if self.robot_ref == self.robot_name else {"robot_folder": self.robot_ref}
        return {
            "kind": "pipeline",
            "robot": self.robot_name,
            **folder,
            "tool": self.tool,
            "model_hash": self.robot.model_hash,
            "datasets": list(self.datasets),
            "sample_rate_hz": self.sample_rate_hz,
            "true_robot_seed": self.true_robot_seed,
        }

    def prepare(self, program: Program, operations: tuple[Operation, ...]) -> tuple[object, ...]:
        """Where the robot stands when each operation starts, at rest [rad]: the first
        operation at the cycle's start (``robots.motion.start_of_cycle``: the program's last
        stop point), each later one where the one before it ends, planned as its sweeps plan
        it at the program's own settings (:meth:`_timeline`, from the previous one's end).
        Those plans are kept (:data:`_REFERENCE`): they are the first point of both of the
        operation's sweeps. The start of an operation not in ``operations`` is planned all
        the same (the chain runs through every operation of the program)."""
        from robots.motion import start_of_cycle

        try:
            q = start_of_cycle(program, self.robot)
        except RobotsError as e:
            raise SweepError(f"{program.path}: cannot plan the program: {e}") from e
        starts = {}
        for op in operations_of(program):
            q0 = tuple(float(x) for x in q)
            starts[op.operation_id] = q0
            value = op.reference_value("v_tcp")  # the program's own code (a cap nothing meets)
            key = (self.robot_ref, self.tool, *op.with_parameter("v_tcp", value), q0)
            plan = _REFERENCE.get(key, functools.partial(self._timeline, op, q0, "v_tcp", value))
            q = plan[3].position_rad
        missing = [op.operation_id for op in operations if op.operation_id not in starts]
        if missing:
            raise SweepError(f"{program.path}: operations {missing} are not the program's")
        return tuple(np.array(starts[op.operation_id], dtype=float) for op in operations)

    @property
    def scan_resolution_s(self) -> float:
        return 1.0 / _SCAN_RATE_HZ

    def scan_duration_s(
        self, operation: Operation, context: object, parameter: str, value: float
    ) -> float:
        return self._sampled_duration_s(operation, context, parameter, value, _SCAN_RATE_HZ)

    def planned_duration_s(
        self, operation: Operation, context: object, parameter: str, value: float
    ) -> float:
        """``plan(...).duration_s`` without sampling the trajectory (the same double,
        :func:`robots.motion.sampling.sampled_duration_s`): what the RAPID writer's refinement
        needs of each setting it tries."""
        return self._sampled_duration_s(operation, context, parameter, value, self.sample_rate_hz)

    def _sampled_duration_s(self, operation, context, parameter, value, rate_hz: float) -> float:
        from robots.motion.sampling import sampled_duration_s

        tl = self._timeline(operation, context, parameter, value)[2]
        return sampled_duration_s(tl.t, rate_hz)

    def plan(
        self, operation: Operation, context: object, parameter: str, value: float
    ) -> PlannedPoint:
        from robots.motion.sampling import sample_timeline

        robot, kin, tl, state = self._timeline(operation, context, parameter, value)
        tcp = not self._dc_side_only
        traj = sample_timeline(kin, robot, tl, self.sample_rate_hz, state, tcp=tcp)
        traj = replace(traj, tool=robot.tool)
        return PlannedPoint(parameter, float(value), traj.duration_s, traj)

    def _timeline(self, operation: Operation, context: object, parameter: str, value: float):
        """The operation planned at one setting from standstill at ``context`` with
        ``weld_time_s = 0`` (the module docstring), shared by the scan and the sweep."""
        q0 = tuple(float(x) for x in np.asarray(context, dtype=float))
        return _timeline(self.robot_ref, self.tool, operation, q0, parameter, float(value))

    def planned_power_w(self, planned: PlannedPoint) -> tuple[np.ndarray, np.ndarray]:
        """(t [s], power [W]) of a planned point as the ``simulated`` data set counts it (the
        planned power a measured log is aligned to, :mod:`sigfit.measured`)."""
        from robots.energy.run import dc_side_run

        try:
            point = dc_side_run(planned.handle, self.robot, datasets=("simulated",))["simulated"]
        except RobotsError as e:
            raise SweepError(f"{planned.parameter} = {planned.value:.6g}: energy chain: {e}") from e
        return point.t_s, point.power_w

    def run(self, planned: PlannedPoint, seed: int) -> dict[str, PointEnergy]:
        from robots.energy.run import dc_side_run, run_trajectory

        deviations = None
        if any(d != "simulated" for d in self.datasets):
            deviations = _deviations(self.robot_ref, self.tool, self.true_robot_seed)
        traj = planned.handle
        try:
            if self._dc_side_only:
                # no supply chain: a point keeps energy, peak and standstill power only,
                # which the DC-side sets take before the DC link (the same numbers)
                points = dc_side_run(
                    traj, self.robot, seed=seed, datasets=self.datasets, deviations=deviations
                )
                return {
                    n: _point_energy(p.duration_s, p.energy_j, p.peak_power_w, p.power_w)
                    for n, p in points.items()
                }
            rec = run_trajectory(
                traj, self.robot, seed=seed, datasets=self.datasets, deviations=deviations
            )
        except RobotsError as e:
            raise SweepError(f"{planned.parameter} = {planned.value:.6g}: energy chain: {e}") from e
        out = {}
        for name in self.datasets:
            result, trace = rec.datasets[name], rec.dataset_power_w(name)
            power = np.empty(0) if trace is None else trace[1]
            out[name] = _point_energy(
                result.duration_s, result.energy_j, result.peak_power_w, power
            )
        return out


def _point_energy(duration_s, energy_j, peak_power_w, power_w: np.ndarray) -> PointEnergy:
    """One data set of a run as a sweep point: energy, peak and standstill power, the last from
    the ends of the trace that data set's energy is counted on (``power_w``:
    ``RunRecord.dataset_power_w``; NaN without one)."""
    standstill = float("nan")
    if power_w.size:
        standstill = float(max(power_w[0], power_w[-1], 0.0))
    return PointEnergy(float(duration_s), float(energy_j), float(peak_power_w), standstill)
