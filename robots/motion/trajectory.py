"""A sampled joint trajectory with its TCP quantities and the instruction of each sample.

:class:`Trajectory` is the hand-over between ``robots.motion`` (which makes it) and
``robots.model.dynamics``, ``robots.energy.plant`` and the energy chain (which consume it).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robots.errors import MotionError
from robots.model.tool import Tool


@dataclass(frozen=True)
class PlannedInstruction:
    """Timing of one instruction of a program in a trajectory.

    Attributes:
        index: position of the instruction in the program's instruction list.
        line: source line in the RAPID module (1-based).
        instruction: the instruction's name, e.g. ``"MoveL"``, ``"SpotL"``, ``"WaitTime"``.
        start_s: time the instruction's motion (or wait) starts [s].
        duration_s: time until the next instruction takes over [s].
        max_acceleration_rad_s2: joint acceleration limits the planner gave this
            instruction's motion (the dynamic model's along its path, × AccSet Acc), or None
            for an instruction without motion [rad/s²]. Length n_joints.
        max_jerk_rad_s3: the matching jerk limits (× AccSet Ramp), or None [rad/s³].
    """

    index: int
    line: int
    instruction: str
    start_s: float
    duration_s: float
    max_acceleration_rad_s2: tuple[float, ...] | None = None
    max_jerk_rad_s3: tuple[float, ...] | None = None


#: The TCP arrays of a Trajectory (all given, or all None: not sampled).
_TCP = ("tcp_position", "tcp_velocity", "tcp_acceleration", "tcp_jerk")
#: The per-sample arrays of a Trajectory, in field order (time first, owner index last).
ARRAYS = (
    "t",
    "q",
    "qd",
    "qdd",
    "qddd",
    "tcp_position",
    "tcp_velocity",
    "tcp_acceleration",
    "tcp_jerk",
    "instruction_index",
)


@dataclass(frozen=True)
class Trajectory:
    """Samples at a fixed rate.

    Attributes:
        t: sample times [s]. Shape (n_samples,).
        q, qd, qdd, qddd: joint position [rad], velocity [rad/s], acceleration [rad/s²] and
            jerk [rad/s³]. Shape (n_samples, n_joints).
        tcp_position, tcp_velocity, tcp_acceleration, tcp_jerk: TCP in the robot base frame
            [m, m/s, m/s², m/s³]. Shape (n_samples, 3). None all four: not sampled (a sweep
            point of the DC-side data sets, whose energy needs the joints only:
            :func:`robots.motion.sampling.sample_timeline` with ``tcp=False``); what needs
            them (:meth:`mean_abs_tcp_jerk_m_s3`, :meth:`to_hdf5`) then raises MotionError.
        instruction_index: index into ``instructions`` of the instruction each sample belongs
            to. Shape (n_samples,).
        instructions: timing of each planned instruction, in program order.
        tool: the load the motion was planned with (the program's tooldata, see
            :mod:`robots.motion.load`); None: the robot's own tool (e.g. :func:`joint_move`).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    qddd: np.ndarray
    tcp_position: np.ndarray | None
    tcp_velocity: np.ndarray | None
    tcp_acceleration: np.ndarray | None
    tcp_jerk: np.ndarray | None
    instruction_index: np.ndarray
    instructions: tuple[PlannedInstruction, ...] = field(default_factory=tuple)
    tool: Tool | None = None

    def __post_init__(self) -> None:
        n = self.t.shape[0]
        if self.t.ndim != 1 or n < 2:
            raise MotionError(
                f"Trajectory.t must be 1-D with >= 2 samples, got shape {self.t.shape}"
            )
        tcp = [getattr(self, name) is None for name in _TCP]
        if any(tcp) and not all(tcp):
            raise MotionError("Trajectory: the TCP arrays are all given or all None")
        present = [name for name in ARRAYS if getattr(self, name) is not None]
        for name in present[1:]:
            a = getattr(self, name)
            if a.shape[0] != n:
                raise MotionError(f"Trajectory.{name} has {a.shape[0]} samples; t has {n}")
        for name in present:
            getattr(self, name).setflags(write=False)

    @property
    def has_tcp(self) -> bool:
        """Whether the TCP quantities were sampled."""
        return self.tcp_jerk is not None

    def _need_tcp(self, what: str) -> None:
        if not self.has_tcp:
            raise MotionError(f"{what} needs the TCP samples; this trajectory was sampled without")

    @property
    def n_samples(self) -> int:
        return int(self.t.shape[0])

    @property
    def n_joints(self) -> int:
        return int(self.q.shape[1])

    @property
    def dt_s(self) -> float:
        """Sample period [s]."""
        return float(self.t[1] - self.t[0])

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0])

    def mean_abs_tcp_jerk_m_s3(self) -> float:
        """Mean over samples of |TCP jerk| (Euclidean norm) [m/s³] (thesis §4.1)."""
        self._need_tcp("the mean TCP jerk")
        return float(np.mean(np.linalg.norm(self.tcp_jerk, axis=1)))

    def to_hdf5(self, group) -> None:
        """Write the samples into an h5py group (``/trajectory`` in plan and run files).

        Datasets: ``t``, ``q``, ``qd``, ``qdd``, ``qddd``, ``tcp_position``, ``tcp_velocity``,
        ``tcp_acceleration``, ``tcp_jerk``, ``instruction_index``, and a compound dataset
        ``instructions`` (index, line, instruction, start_s, duration_s).
        """
        self._need_tcp("a plan or run file")
        for name in ARRAYS:
            group.create_dataset(name, data=getattr(self, name), compression="gzip")
        group["t"].attrs["unit"] = "s"
        for name, unit in (
            ("q", "rad"),
            ("qd", "rad/s"),
            ("qdd", "rad/s^2"),
            ("qddd", "rad/s^3"),
            ("tcp_position", "m"),
            ("tcp_velocity", "m/s"),
            ("tcp_acceleration", "m/s^2"),
            ("tcp_jerk", "m/s^3"),
        ):
            group[name].attrs["unit"] = unit
        dtype = np.dtype(
            [
                ("index", "i8"),
                ("line", "i8"),
                ("instruction", "S16"),
                ("start_s", "f8"),
                ("duration_s", "f8"),
            ]
        )
        rows = np.array(
            [
                (p.index, p.line, p.instruction.encode(), p.start_s, p.duration_s)
                for p in self.instructions
            ],
            dtype=dtype,
        )
        group.create_dataset("instructions", data=rows)

    @classmethod
    def from_hdf5(cls, group) -> Trajectory:
        """Read what :meth:`to_hdf5` wrote."""
        arrays = {name: np.asarray(group[name][()]) for name in ARRAYS}
        rows = group["instructions"][()] if "instructions" in group else []
        instructions = tuple(
            PlannedInstruction(
                int(r["index"]),
                int(r["line"]),
                r["instruction"].decode(),
                float(r["start_s"]),
                float(r["duration_s"]),
            )
            for r in rows
        )
        return cls(**arrays, instructions=instructions)
