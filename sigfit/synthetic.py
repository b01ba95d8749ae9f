"""An analytic stand-in robot for sweeps: closed-form durations and energies, exactly repeatable.

It is not a robot model: it exists so that the sweep grid, the fit, the library, the batch
engine (workers, journal, resume, Dask) can be tested in milliseconds, independent of the
physics. Its behaviour is chosen to have the features that matter for signatures:

- duration of a move: trapezoidal speed profile with a jerk ramp, t = L/v + v/a + a_max/j when
  the move reaches cruise speed (else 2·√(L/a) + a_max/j), for the TCP distance L and for the
  reorientation angle θ (the slower wins), with v capped at ``max_speed_m_s`` (the "joint
  limit" that makes the fastest settings flat, as on a real robot);
- energy of a move of duration T: c_kin·L²/T + c_ori·θ²/T + c_acc·L·a/a_max + P_hold·T, convex
  in T with a minimum (friction and copper losses fall as 1/T, holding power grows with T);
- peak power of a move of duration T: P_hold + k_peak·(c_kin·L² + c_ori·θ²)/T², the largest
  over the operation's moves (the inertial power of a time-scaled profile, ∝ 1/T², on the
  holding floor), and standstill power P_hold; the same in every data set except ``measured``,
  which adds the idle power;
- data sets: ``simulated`` is that energy; ``torque_based`` = 1.06 × it + 0.3 % seeded noise;
  ``measured`` = torque_based + idle power × T + 0.5 % seeded noise.

Joint targets have no TCP position here: a jointtarget stands for the pseudo-position
0.5 m/rad × (q1, q2, q3) and the angle |(q4, q5, q6)|. All constants are "estimated: chosen
to put the energy minimum between 1.3 and 2 × the fastest duration of a 1 m move".
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from robots.motion.settings import MotionSettings
from robots.rapid.program import AccSet, JointTarget, MoveInstruction, Program
from sigfit.evaluator import PlannedPoint, PointEnergy
from sigfit.operation import Operation


def _pose(target) -> tuple[np.ndarray, np.ndarray]:
    """(position [m] (3,), orientation as unit quaternion (4,) or angles (3,))."""
    if isinstance(target, JointTarget):
        q = np.asarray(target.joints_rad[:6], dtype=float)
        return 0.5 * q[:3], np.concatenate([[np.nan], q[3:6]])
    return (
        np.asarray(target.frame.position_m, dtype=float),
        np.asarray(target.frame.orientation_wxyz, dtype=float),
    )


def _angle_rad(o0: np.ndarray, o1: np.ndarray) -> float:
    if np.isnan(o0[0]) or np.isnan(o1[0]):  # joint-target angles
        a0 = o0[1:] if np.isnan(o0[0]) else np.zeros(3)
        a1 = o1[1:] if np.isnan(o1[0]) else np.zeros(3)
        return float(np.linalg.norm(a1 - a0))
    dot = abs(float(np.dot(o0, o1)) / (np.linalg.norm(o0) * np.linalg.norm(o1)))
    return 2.0 * math.acos(min(1.0, dot))


def _profile_time_s(
    distance: float, speed: float, accel: float, jerk: float, max_accel: float
) -> float:
    """Trapezoid with jerk ramps: L/v + v/a + a_max/j, or 2·√(L/a) + a_max/j without cruise.

    The ramp term uses the full acceleration a_max so that the duration grows monotonically as
    AccSet lowers a (a/j would shrink with a and make short moves faster at lower Acc).
    """
    if distance <= 0.0:
        return 0.0
    ramp = max_accel / jerk
    if distance >= speed * speed / accel:
        return distance / speed + speed / accel + ramp
    return 2.0 * math.sqrt(distance / accel) + ramp


@dataclass(frozen=True)
class SyntheticEvaluator:
    """Closed-form "robot" for tests; see the module docstring for the model.

    Attributes:
        name: the name it is filed under in a library.
        max_speed_m_s: TCP speed cap [m/s] (stands for the joint speed limits).
        max_ori_rad_s: reorientation speed cap [rad/s].
        max_accel_m_s2, max_ori_accel_rad_s2: accelerations at AccSet 100 % [m/s², rad/s²].
        max_jerk_m_s3, max_ori_jerk_rad_s3: jerks at AccSet Ramp 100 % [m/s³, rad/s³].
        c_kin_js_m2: speed-loss coefficient [J·s/m²].
        c_ori_js_rad2: reorientation-loss coefficient [J·s/rad²].
        c_acc_j_m: acceleration-loss coefficient [J/m].
        hold_power_w: power while moving that does not depend on speed, and at standstill [W].
        k_peak: peak over the move's mean speed-loss power [-].
        idle_power_w: cabinet standstill power seen only by ``measured`` [W].
        min_move_time_s: shortest move [s].
        datasets: data sets produced.
        point_delay_s: wall time each energy run sleeps [s], to stand in for the physics' cost
            in tests of interruption and parallelism (no effect on any number).
    """

    name: str = "synthetic"
    max_speed_m_s: float = 2.0
    max_ori_rad_s: float = 3.0
    max_accel_m_s2: float = 10.0
    max_ori_accel_rad_s2: float = 20.0
    max_jerk_m_s3: float = 50.0
    max_ori_jerk_rad_s3: float = 100.0
    c_kin_js_m2: float = 1000.0
    c_ori_js_rad2: float = 80.0
    c_acc_j_m: float = 150.0
    hold_power_w: float = 300.0
    k_peak: float = 3.0
    idle_power_w: float = 450.0
    min_move_time_s: float = 0.05
    datasets: tuple[str, ...] = ("simulated", "torque_based", "measured")
    point_delay_s: float = 0.0

    @property
    def robot_name(self) -> str:
        return self.name

    def identity(self) -> dict:
        constants = asdict(self)
        del constants["point_delay_s"]  # changes no number, so it must not change the journal key
        text = json.dumps(constants, sort_keys=True)
        return {
            "kind": "synthetic",
            "robot": self.name,
            "model_hash": hashlib.sha256(text.encode()).hexdigest(),
            **constants,
        }

    def prepare(self, program: Program, operations: tuple[Operation, ...]) -> tuple[object, ...]:
        """Context = the start stop point's pose (position, orientation)."""
        return tuple(_pose(program.instructions[op.start_index].target) for op in operations)

    def _move_terms(self, start, move: MoveInstruction, settings: MotionSettings):
        pos, ori = _pose(move.target)
        distance = float(np.linalg.norm(pos - start[0]))
        angle = _angle_rad(start[1], ori)
        speed = min(
            move.speed.v_tcp_m_s * settings.override_percent / 100.0,
            settings.max_tcp_m_s,
            self.max_speed_m_s,
        )
        omega = min(move.speed.v_ori_rad_s * settings.override_percent / 100.0, self.max_ori_rad_s)
        acc, ramp = settings.acc_percent / 100.0, settings.ramp_percent / 100.0
        t_lin = _profile_time_s(
            distance,
            speed,
            self.max_accel_m_s2 * acc,
            self.max_jerk_m_s3 * ramp,
            self.max_accel_m_s2,
        )
        t_ori = _profile_time_s(
            angle,
            omega,
            self.max_ori_accel_rad_s2 * acc,
            self.max_ori_jerk_rad_s3 * ramp,
            self.max_ori_accel_rad_s2,
        )
        time_s = max(t_lin, t_ori, self.min_move_time_s)
        if move.time_s is not None:  # \T: the move takes its given time
            time_s = max(move.time_s * 100.0 / settings.override_percent, self.min_move_time_s)
        energy = (
            self.c_kin_js_m2 * distance**2 / time_s
            + self.c_ori_js_rad2 * angle**2 / time_s
            + self.c_acc_j_m * distance * acc
            + self.hold_power_w * time_s
        )
        peak = (
            self.hold_power_w
            + self.k_peak
            * (self.c_kin_js_m2 * distance**2 + self.c_ori_js_rad2 * angle**2)
            / time_s**2
        )
        return (pos, ori), time_s, energy, peak

    scan_resolution_s = 0.0  # closed form: the scan is exact

    def scan_duration_s(
        self, operation: Operation, context: object, parameter: str, value: float
    ) -> float:
        return self.plan(operation, context, parameter, value).duration_s

    def plan(
        self, operation: Operation, context: object, parameter: str, value: float
    ) -> PlannedPoint:
        instructions, settings = operation.with_parameter(parameter, value)
        pose, total_t, total_e, peak = context, 0.0, 0.0, self.hold_power_w
        for ins in instructions:
            if isinstance(ins, MoveInstruction):
                pose, t, e, p = self._move_terms(pose, ins, settings)
                total_t += t
                total_e += e
                peak = max(peak, p)
            elif isinstance(ins, AccSet):
                settings = settings.after(ins)
        return PlannedPoint(parameter, float(value), total_t, (total_t, total_e, peak))

    def run(self, planned: PlannedPoint, seed: int) -> dict[str, PointEnergy]:
        time_s, energy, peak = planned.handle
        if self.point_delay_s > 0.0:
            time.sleep(self.point_delay_s)
        noise = np.random.default_rng(seed).standard_normal(2)
        torque = 1.06 * energy * (1.0 + 0.003 * noise[0])
        measured = (torque + self.idle_power_w * time_s) * (1.0 + 0.005 * noise[1])
        values = {"simulated": energy, "torque_based": torque, "measured": measured}
        idle = {"simulated": 0.0, "torque_based": 0.0, "measured": self.idle_power_w}
        return {
            k: PointEnergy(time_s, float(values[k]), peak + idle[k], self.hold_power_w + idle[k])
            for k in self.datasets
        }
