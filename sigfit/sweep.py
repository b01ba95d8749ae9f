"""Sweeps: one operation run at a series of settings of one motion parameter (thesis §3.2).

From the fastest setting downwards (paper A: v_tcp, v_ori, AccSet Acc, AccSet Ramp), the
grid is placed in parameter space so that the durations spread from the fastest d̲ up to
about ``span``·d̲ (2.5 by default): a coarse duration-only scan (``scan_duration_s``: no
energy, and for the real robot a coarse sample rate) finds where the parameter starts to
bind (the "knee": above it the move is limited by something else and the duration does not
change) and where the duration reaches ``span``·d̲ (geometric steps, but once two scan
points bind, a step aimed at span·d̲ by the power law through them, :func:`_aimed_step`;
a last scan point just beyond span·d̲ is the grid's end); the sweep points are
then geometric in the parameter between the two, and only they are run through the energy
chain. Sweeping stops early once the energy minimum is clear (two points past the minimum
that are both ``stop_rise`` above it) and the durations have reached ``stop_after_span``·d̲,
because slowing down further only costs energy.

Only v_tcp and v_ori skip a flat stretch at the top (a programmed v7000 that the joints cap);
for AccSet the program's own value is always the first point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sigfit.errors import SweepError
from sigfit.evaluator import PlannedPoint, PointEvaluator, derive_seed
from sigfit.operation import PARAMETER_UNITS, Operation

# A setting that slows the operation by less than this fraction of d̲ does not bind (0.5 %:
# estimated, five samples of a 1 s move at the planner's 1 kHz).
FLAT_FRACTION = 5e-3
# A parameter whose whole allowed range lengthens the operation by less than this is reported
# as "insensitive" instead of fitted (estimated: below 5 % there is nothing to optimise).
_MIN_SPREAD = 0.05
_MAX_SCAN = 24
# The parameters whose sweeps skip a flat stretch at the top and start at its knee (a
# programmed v7000 that the joints cap; see sweep_grid).
_KNEE_PARAMETERS = ("v_tcp", "v_ori")
# Scan steps per factor ``span`` of the parameter. With a knee: 2 (ratio √span), because the
# grid starts at the knee, which the scan's first binding points locate; with 1 step the
# synthetic robot's knee (at 2.0 m/s, scanned from v2800) was placed at 1.27 m/s and the
# inversion erred by 3.5 % in the gap above it. AccSet: 1 (ratio span: 100 → 40 → 20 %),
# because its grid starts at the program's own value and the scan only finds its end.
# Measured on Station A's R1 and R4 with 1 step for every parameter: 512 → 377 plans, every
# signature's R² within 0.005.
_SCAN_STEPS_WITH_KNEE = 2
_SCAN_STEPS_WITHOUT_KNEE = 1
_MIN_POINTS_BEFORE_STOP = 6
# Where the scan aims at the duration it must reach (_aimed_step), it aims this much beyond
# it [1] (choice: the power law through the last two points under-estimates how fast the
# duration grows as a cruise takes over, so it falls a little short more often than long;
# 3 % beyond brackets the target with one step in most sweeps, and the grid's end is
# interpolated between the two points that bracket it).
_AIM_BEYOND = 1.03
# A last scan point at most this far beyond span·d̲ [1] is the grid's end itself, instead of
# the setting interpolated at span·d̲ (one plan fewer; the sweep then spans up to 6 % more).
_END_BEYOND = 1.06


@dataclass(frozen=True)
class Sweep:
    """The points of one operation × parameter sweep, fastest first.

    Attributes:
        operation_id: the operation.
        parameter: ``"v_tcp"``, ``"v_ori"``, ``"acc"`` or ``"ramp"``.
        parameter_values: the settings [m/s, rad/s or %]. Shape (n,).
        planned_durations_s: planned duration at each setting [s]. Shape (n,).
        durations_s: per data set, the duration the energy chain reports [s]. Shape (n,) each.
        energies_j: per data set, the energy [J]. Shape (n,) each.
        peak_powers_w: per data set, the peak power of the same run [W]. Shape (n,) each;
            empty for a sweep made before peaks were recorded (or by an evaluator without).
        standstill_powers_w: per data set, the power at the run's ends, where the robot stands
            at its stop points [W]. Shape (n,) each; empty as ``peak_powers_w``.
        status: ``"ok"``, or ``"insensitive"`` when the parameter barely changes the duration
            (then the arrays hold the plan-only scan and the energies are empty).
        message: what happened, with figures.
        seed: the sweep's seed (point k uses ``derive_seed(seed, k)``).
    """

    operation_id: str
    parameter: str
    parameter_values: np.ndarray
    planned_durations_s: np.ndarray
    durations_s: dict[str, np.ndarray] = field(default_factory=dict)
    energies_j: dict[str, np.ndarray] = field(default_factory=dict)
    status: str = "ok"
    message: str = ""
    seed: int = 0
    peak_powers_w: dict[str, np.ndarray] = field(default_factory=dict)
    standstill_powers_w: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # Own read-only float copies: freezing must not touch the caller's arrays.
        as_array = lambda a: np.array(a, dtype=float)  # noqa: E731
        object.__setattr__(self, "parameter_values", as_array(self.parameter_values))
        object.__setattr__(self, "planned_durations_s", as_array(self.planned_durations_s))
        for name in ("durations_s", "energies_j", "peak_powers_w", "standstill_powers_w"):
            object.__setattr__(self, name, {k: as_array(v) for k, v in getattr(self, name).items()})
        if self.parameter not in PARAMETER_UNITS:
            raise SweepError(
                f"Sweep.parameter {self.parameter!r}; allowed {tuple(PARAMETER_UNITS)}"
            )
        if self.status not in ("ok", "insensitive"):
            raise SweepError(f"Sweep.status {self.status!r}; allowed 'ok', 'insensitive'")
        n = np.asarray(self.parameter_values).shape
        arrays = [
            self.parameter_values,
            self.planned_durations_s,
            *self.durations_s.values(),
            *self.energies_j.values(),
            *self.peak_powers_w.values(),
            *self.standstill_powers_w.values(),
        ]
        for a in arrays:
            if np.asarray(a).shape != n:
                raise SweepError(
                    f"sweep {self.operation_id}/{self.parameter}: array shapes "
                    f"{[np.asarray(x).shape for x in arrays]} differ"
                )
        if set(self.durations_s) != set(self.energies_j):
            raise SweepError(
                f"sweep {self.operation_id}/{self.parameter}: data sets "
                f"{sorted(self.durations_s)} vs {sorted(self.energies_j)}"
            )
        for name in ("peak_powers_w", "standstill_powers_w"):
            extra = set(getattr(self, name)) - set(self.energies_j)
            if extra:
                raise SweepError(
                    f"sweep {self.operation_id}/{self.parameter}: {name} of data sets "
                    f"{sorted(extra)} without energies"
                )
        for a in arrays:
            a.setflags(write=False)

    @property
    def parameter_unit(self) -> str:
        return PARAMETER_UNITS[self.parameter]

    @property
    def n_points(self) -> int:
        return int(np.asarray(self.parameter_values).size)

    @property
    def datasets(self) -> tuple[str, ...]:
        return tuple(sorted(self.energies_j))

    def to_dict(self) -> dict:
        """JSON-able form; floats survive ``json`` exactly (repr round-trips doubles)."""
        return {
            "operation_id": self.operation_id,
            "parameter": self.parameter,
            "parameter_values": [float(v) for v in self.parameter_values],
            "planned_durations_s": [float(v) for v in self.planned_durations_s],
            "durations_s": {k: [float(v) for v in a] for k, a in sorted(self.durations_s.items())},
            "energies_j": {k: [float(v) for v in a] for k, a in sorted(self.energies_j.items())},
            "status": self.status,
            "message": self.message,
            "seed": int(self.seed),
            "peak_powers_w": {
                k: [float(v) for v in a] for k, a in sorted(self.peak_powers_w.items())
            },
            "standstill_powers_w": {
                k: [float(v) for v in a] for k, a in sorted(self.standstill_powers_w.items())
            },
        }

    @classmethod
    def from_dict(cls, data: dict) -> Sweep:
        arr = lambda v: np.asarray(v, dtype=float)  # noqa: E731
        return cls(
            operation_id=data["operation_id"],
            parameter=data["parameter"],
            parameter_values=arr(data["parameter_values"]),
            planned_durations_s=arr(data["planned_durations_s"]),
            durations_s={k: arr(v) for k, v in data["durations_s"].items()},
            energies_j={k: arr(v) for k, v in data["energies_j"].items()},
            status=data["status"],
            message=data["message"],
            seed=int(data["seed"]),
            # absent in journals and tables written before peaks were recorded
            peak_powers_w={k: arr(v) for k, v in data.get("peak_powers_w", {}).items()},
            standstill_powers_w={k: arr(v) for k, v in data.get("standstill_powers_w", {}).items()},
        )


def _interp_log(d_target: float, d: np.ndarray, p: np.ndarray) -> float:
    """log p at duration d_target, linear in (log d, log p) on the increasing part of (d, p)."""
    return float(np.exp(np.interp(math.log(d_target), np.log(d), np.log(p))))


def sweep_grid(
    operation: Operation,
    evaluator: PointEvaluator,
    context: object,
    parameter: str,
    n_points: int = 12,
    span: float = 2.5,
) -> tuple[list[float], dict, str]:
    """Place the sweep's settings (plan-only); see the module docstring.

    Returns:
        (values fastest first, {value: scanned duration [s]}, message). ``values`` is empty
        when the parameter is insensitive; the message then says why.
    """
    p_ref = operation.reference_value(parameter)
    p_low = operation.lowest_value(parameter)
    scanned: dict[float, float] = {}

    def scan(p: float) -> float:
        if p not in scanned:
            scanned[p] = evaluator.scan_duration_s(operation, context, parameter, p)
        return scanned[p]

    # Plan-only scan, geometric downwards (_SCAN_STEPS_WITH/WITHOUT_KNEE), until the duration
    # reaches span·d̲ or the lowest allowed setting. Coarse on purpose (the planner's time
    # dominates a sweep): between scan points d(p) is smooth and is interpolated in
    # (log d, log p).
    knee = parameter in _KNEE_PARAMETERS
    ratio = span ** (1.0 / (_SCAN_STEPS_WITH_KNEE if knee else _SCAN_STEPS_WITHOUT_KNEE))
    scan_p, scan_d = [p_ref], [scan(p_ref)]
    flat = FLAT_FRACTION * scan_d[0] + evaluator.scan_resolution_s
    while len(scan_p) < _MAX_SCAN and scan_p[-1] > p_low and scan_d[-1] < span * scan_d[0]:
        step = _aimed_step(scan_p, scan_d, span * scan_d[0], flat, ratio)
        scan_p.append(p_low if scan_p[-1] / step < p_low * (1 + 1e-9) else scan_p[-1] / step)
        scan_d.append(scan(scan_p[-1]))
    d0 = scan_d[0]
    unit = PARAMETER_UNITS[parameter]
    if max(scan_d) < d0 * (1.0 + _MIN_SPREAD):
        return (
            [],
            scanned,
            (
                f"insensitive: {parameter} from {p_ref:.4g} down to {scan_p[-1]:.4g} {unit} "
                f"changes the duration only from {d0:.4f} s to {max(scan_d):.4f} s "
                f"(< {100 * _MIN_SPREAD:.0f} %)"
            ),
        )
    p_arr, d_arr = np.array(scan_p), np.array(scan_d)
    # The fastest point: the slowest scanned setting that does not yet lengthen the operation
    # (a programmed v7000 on a move that the joints limit to 1.5 m/s would otherwise waste
    # points on a flat stretch and write an absurd speed back). Only the velocities have such
    # flat stretches; for AccSet the program's own value stays the first point.
    i_flat = 0
    if knee:
        while i_flat + 1 < len(d_arr) and abs(d_arr[i_flat + 1] - d0) <= flat:
            i_flat += 1
    p_start = float(p_arr[i_flat])
    p_knee = p_start
    if i_flat > 0:
        # Past the knee the duration grows as a power of 1/p (≈ 1/p for a cruise L/v); the two
        # first binding scan points give the power, and the knee is where that law meets d̲.
        p1, d1 = float(p_arr[i_flat + 1]), float(d_arr[i_flat + 1])
        alpha = 1.0
        if i_flat + 2 < len(p_arr) and d_arr[i_flat + 2] > d1:
            alpha = math.log(d_arr[i_flat + 2] / d1) / math.log(p1 / p_arr[i_flat + 2])
        p_knee = min(p_start, max(p1, p1 * (d1 / d0) ** (1.0 / max(alpha, 1e-3))))
    d_end = min(span * d0, float(d_arr.max()))
    d_tail, p_tail = np.maximum.accumulate(d_arr[i_flat:]), p_arr[i_flat:]
    keep = np.concatenate([[True], np.diff(d_tail) > 0.0])
    p_end = _interp_log(d_end, d_tail[keep], p_tail[keep])
    if span * d0 <= d_arr[-1] <= _END_BEYOND * span * d0 and p_arr[-1] < p_knee:
        p_end = float(p_arr[-1])  # the last scan point, just beyond the span: planned already
    grid = np.geomspace(p_knee, p_end, n_points)[1:]
    grid[-1] = p_end  # geomspace's round-off must not step below the controller's floor
    grid = np.clip(grid, p_low, p_ref)
    _reuse_scan_points(grid, p_arr[i_flat + 1 :], math.log(p_knee / p_end) / (n_points - 1))
    values = [p_start] + [float(v) for v in grid]
    msg = (
        f"{parameter} {values[0]:.4g} → {values[-1]:.4g} {unit}, planned "
        f"{d0:.4f} s → ≈{d_end:.4f} s ({d_end / d0:.2f}×)"
    )
    return values, scanned, msg


def _aimed_step(
    scan_p: list[float],
    scan_d: list[float],
    d_target: float,
    flat: float,
    ratio: float,
) -> float:
    """The factor the scan divides its last setting by next: ``ratio``, or, where its last
    two points both bind (durations more than ``flat`` [s] apart), the factor that the power
    law through them (d ∝ p^−α) says reaches ``d_target`` · _AIM_BEYOND, if that is larger;
    at most ratio² (where d grows slowly with p the fixed ratio took up to 12 scans to reach
    the target, of which the grid reuses ~5: the others were plans for nothing; past the
    knee d(p) bends up in log-log, so the power law's aim lands beyond the target, and the
    cap keeps that overshoot within what interpolating the grid's end can bridge)."""
    if len(scan_p) < 2 or scan_d[-1] - scan_d[-2] <= flat or scan_d[-2] - scan_d[0] <= flat:
        return ratio
    alpha = math.log(scan_d[-1] / scan_d[-2]) / math.log(scan_p[-2] / scan_p[-1])
    aim = (_AIM_BEYOND * d_target / scan_d[-1]) ** (1.0 / alpha)
    return float(min(max(ratio, aim), ratio * ratio))


def _reuse_scan_points(grid: np.ndarray, scanned: np.ndarray, step: float) -> None:
    """Move grid points onto binding scan points, in place: each scan point strictly inside
    the grid's range takes the place of the grid point nearest it in log p if that one lies
    within half a grid step ``step`` (in log p) and has not been moved yet. Its plan is then
    already made; the grid stays decreasing and within half a step of geometric. The last
    point (the end the span asks for) stays."""
    if not step > 0.0 or len(grid) < 2:
        return
    log_grid = np.log(grid[:-1])
    moved = np.zeros(len(log_grid), bool)
    for c in scanned:
        if not grid[-1] < c < grid[0] * math.exp(step):
            continue
        gap = np.abs(log_grid - math.log(c))
        k = int(np.argmin(gap))
        if gap[k] <= 0.5 * step and not moved[k]:
            grid[k], moved[k] = c, True


def sweep_operation(
    operation: Operation,
    evaluator: PointEvaluator,
    parameter: str,
    context: object = None,
    n_points: int = 12,
    span: float = 2.5,
    seed: int = 0,
    stop_dataset: str = "simulated",
    stop_rise: float | None = 0.10,
    stop_after_span: float = 1.5,
) -> Sweep:
    """Run ``operation`` at a series of settings of ``parameter`` and collect the energies.

    Args:
        operation: the move operation (from :func:`sigfit.operations`).
        evaluator: the robot (plan + energy chain).
        parameter: ``"v_tcp"``, ``"v_ori"``, ``"acc"`` or ``"ramp"``.
        context: the evaluator's context for this operation (``evaluator.prepare``).
        n_points: sweep points, fastest first (≥ 4, the curve has 4 parameters).
        span: the slowest point aims at ``span`` × the fastest duration (> 1).
        seed: seed of the sweep; point k runs with ``derive_seed(seed, k)``.
        stop_dataset: the data set whose energy decides the early stop.
        stop_rise: stop once two points past the minimum are this fraction above it
            (None: never stop early) ...
        stop_after_span: ... but not before the duration reaches this multiple of the
            fastest, so that paper A's comparison at 1.25× and 1.5× stays inside every range.

    Raises:
        SweepError: bad arguments, or the planner/energy chain failed at a setting (wrapped,
            with the setting).
    """
    if n_points < 4:
        raise SweepError(f"n_points = {n_points}; a sweep needs >= 4 points for 4 ψ")
    if not span > 1.0:
        raise SweepError(f"span = {span!r}; must be > 1 (a multiple of the fastest duration)")
    values, scanned, msg = sweep_grid(operation, evaluator, context, parameter, n_points, span)
    if not values:
        ps = sorted(scanned, reverse=True)
        return Sweep(
            operation.operation_id,
            parameter,
            np.array(ps),
            np.array([scanned[p] for p in ps]),
            status="insensitive",
            message=msg + " (scan durations)",
            seed=seed,
        )
    planned: dict[float, PlannedPoint] = {}
    durations: dict[str, list[float]] = {}
    energies: dict[str, list[float]] = {}
    peaks: dict[str, list[float]] = {}
    standstills: dict[str, list[float]] = {}
    done: list[float] = []
    for k, p in enumerate(values):
        point = planned[p] = evaluator.plan(operation, context, parameter, p)
        if done and point.duration_s <= planned[done[-1]].duration_s:
            # Not slower than the last point (the planner's durations are not strictly
            # monotone where a joint limit saturates, robots/motion/MOTION.md): such a point says
            # nothing about g(d) and would break the monotone inversion, so it is left out.
            continue
        result = evaluator.run(point, derive_seed(seed, k))
        for name, r in result.items():
            durations.setdefault(name, []).append(r.duration_s)
            energies.setdefault(name, []).append(r.energy_j)
            peaks.setdefault(name, []).append(r.peak_power_w)
            standstills.setdefault(name, []).append(r.standstill_power_w)
        done.append(p)
        e = energies.get(stop_dataset)
        if stop_rise is not None and e is not None and len(e) >= _MIN_POINTS_BEFORE_STOP:
            e_min = min(e)
            reached = planned[p].duration_s >= stop_after_span * planned[values[0]].duration_s
            if reached and e.index(e_min) <= len(e) - 3 and min(e[-2:]) > (1.0 + stop_rise) * e_min:
                msg += f"; stopped after {len(e)} points, energy minimum clear"
                break
    return Sweep(
        operation.operation_id,
        parameter,
        np.array(done),
        np.array([planned[p].duration_s for p in done]),
        {k: np.array(v) for k, v in durations.items()},
        {k: np.array(v) for k, v in energies.items()},
        status="ok",
        message=msg,
        seed=seed,
        # an evaluator without peaks (NaN) leaves them out rather than store NaNs
        peak_powers_w={k: np.array(v) for k, v in peaks.items() if np.all(np.isfinite(v))},
        standstill_powers_w={
            k: np.array(v) for k, v in standstills.items() if np.all(np.isfinite(v))
        },
    )
