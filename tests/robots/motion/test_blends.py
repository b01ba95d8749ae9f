"""Blends over a dense v_tcp grid: durations continuous and non-increasing, energy continuous.

Three blended programs of the IRB 6640 with its spot gun, every move's speed data scaled
together as a v_tcp signature sweep does (sigfit.operation.Operation.with_parameter):
a MoveJ z100 handing over to a SpotL (Station A's approach, R4.op00), two MoveL joined by a
z50 corner, and three joint moves joined by z100/z50 zones.

The physical bounds the tests use:

- **Non-increasing.** A higher speed never makes a move slower: every limit the planner
  applies is the same or looser.
- **Elasticity ≤ 1.** Every part of a move's duration is either independent of v_tcp
  (joint-limit-bound stretches) or falls as 1/v_tcp (cruise L/v, a move stretched uniformly
  in time to its TCP speed, a corner speed in proportion to v): d(v) = a + L/v with a, L ≥ 0,
  so -dlog d/dlog v = (L/v)/d ≤ 1, i.e. d(v₁)·v₁ ≤ d(v₂)·v₂ for v₁ < v₂. A step in the
  duration (R4.op00 before: 2.28 → 2.62 s for a 6.5 % speed step, elasticity 2.1) breaks it.
- **Continuity by refinement.** The grid interval whose change stands out most from its
  neighbours' (a step adds to one interval only) is halved six times, following the half
  with the larger change. A continuous quantity's change then shrinks with the interval, to
  at most its largest elasticity × the interval's width in log v × its value; a step keeps
  its size.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from robots.energy.run import run_trajectory
from robots.motion import MotionSettings, plan_instructions
from robots.motion.frames import robtarget_at
from robots.motion.planner import plan_timeline
from robots.rapid.program import Frame, JointTarget, MoveInstruction, RobTarget, SourceRef
from tests.rapid_programs import FINE, GUN, speed, spot_data, spot_gun, zone

Q_HOME = np.radians([0.0, -15.0, 10.0, 0.0, 50.0, 0.0])  # Station A's jHome
Q_A = np.radians([0.0, 10.0, -20.0, 0.0, 40.0, 0.0])
Q_B = np.radians([30.0, 20.0, -10.0, 20.0, 50.0, -30.0])
Q_C = np.radians([40.0, 5.0, -30.0, 10.0, 60.0, -20.0])
R4_GUN = spot_gun((0.45, 0.0, 0.35), (0.3, 0.0, 0.0))
R4_G1_A = RobTarget(
    Frame((1.76186, -1.02527, 1.2114), (0.205248, -0.084026, 0.950277, -0.2186)),
    (-1, -1, -1, 0),
    (9e9,) * 6,
    "pR4_G1_A",
)
R4_G1_W1 = RobTarget(
    Frame((1.84496, -1.05552, 1.0952), (0.190134, -0.086373, 0.954803, -0.211516)),
    (-1, -1, -1, 0),
    (9e9,) * 6,
    "pR4_G1_W1",
)
#: v100 .. v3000, 200 speeds geometrically spaced (1.7 % apart); the default run takes every
#: 5th (40 speeds, 9 % apart: still finer than the 14 % step of R4.op00 before), the slow run
#: all of them.
V_GRID = np.geomspace(0.1, 3.0, 200)
GRID_STEPS = [5, pytest.param(1, marks=pytest.mark.slow)]
#: Relative tolerance of "non-increasing" and of the elasticity bound: the duration change a
#: 0.5 % speed change can cause on the move (elasticity ≤ 1, above). What remains below it:
#: ruckig's time-synchronised corner from a moving state is only piecewise smooth in its
#: arrival speed (an axis's blocked interval moves the synchronised duration by up to 3 %
#: of the corner), and the section ladder's rungs (+0.5 % stretched rungs); measured: rises
#: ≤ 0.1 % and falls ≤ 0.3 % of the move beyond 1/v on these programs. The 0.15-0.33 s
#: steps these tests exist for are 7-15 %.
D_RTOL = 5e-3
#: Halvings of the most step-like grid interval (to 1/64 of it: 0.13 % in v on the default
#: grid, 0.03 % on the full one).
REFINEMENTS = 6


def _robtarget(kin, q, name: str) -> RobTarget:
    return robtarget_at(kin, q, GUN, name)


def _move(kind, target, v, z=FINE, line=1, tool=GUN) -> MoveInstruction:
    spot = spot_data(1, tip_force_n=3500.0) if kind == "SpotL" else None
    return MoveInstruction(
        kind, target, speed(v), z, tool, None, None, spot, SourceRef("blend.mod", line, 5)
    )


def _programs(kin) -> dict:
    """name -> (start joints, instructions at v_tcp = 1 m/s; speeds scale with v)."""
    b, c = _robtarget(kin, Q_B, "pB"), _robtarget(kin, Q_C, "pC")
    return {
        # Station A's R4.op00 (assets/stations/station_a/r4.mod, before its regeneration):
        # from jHome, MoveJ pR4_G1_A v3000 z100 onto SpotL pR4_G1_W1 v1500, gun cog 300 mm.
        "MoveJ z100 -> SpotL": (
            Q_HOME,
            [
                _move("MoveJ", R4_G1_A, 1.0, zone(100), 1, R4_GUN),
                _move("SpotL", R4_G1_W1, 0.5, FINE, 2, R4_GUN),
            ],
        ),
        "MoveL z50 -> MoveL": (
            Q_A,
            [_move("MoveL", b, 1.0, zone(50), 1), _move("MoveL", c, 0.5, FINE, 2)],
        ),
        "MoveJ z100 -> MoveJ z50 -> MoveAbsJ": (
            Q_A,
            [
                _move("MoveJ", b, 1.0, zone(100), 1),
                _move("MoveJ", c, 1.0, zone(50), 2),
                _move("MoveAbsJ", JointTarget(tuple(Q_HOME), (9e9,) * 6, "jHome"), 1.0, FINE, 3),
            ],
        ),
    }


def _at_speed(instructions, v: float):
    return [
        replace(i, speed=replace(i.speed, v_tcp_m_s=i.speed.v_tcp_m_s * v, name=None))
        for i in instructions
    ]


def _duration(kin, robot, program, v: float) -> float:
    q0, ins = program
    tl, _ = plan_timeline(kin, robot, _at_speed(ins, v), q0, MotionSettings(), 0.0)
    return float(tl.t)


def _energy(robot, program, v: float) -> float:
    """Energy of the simulated data set (nominal robot: mechanical, copper, drives) [J]."""
    q0, ins = program
    traj = plan_instructions(_at_speed(ins, v), robot, q0, weld_time_s=0.0)
    rec = run_trajectory(traj, robot, datasets=("simulated",))
    return float(rec.datasets["simulated"].energy_j)


def _most_step_like(values: np.ndarray) -> int:
    """The grid interval whose change in log(value) stands out most from its neighbours'
    (a step adds to one interval; a smooth trend changes all alike)."""
    dl = np.diff(np.log(values))
    excess = np.abs(dl[1:-1] - 0.5 * (dl[:-2] + dl[2:]))
    return int(np.argmax(excess)) + 1


def _refined_change(f, v_lo: float, v_hi: float) -> tuple[float, float, float]:
    """(|f(v_hi) - f(v_lo)|, the change left after halving the interval REFINEMENTS times in
    log v, following the half with the larger change, and that last interval's width in
    log v)."""
    f_lo, f_hi = f(v_lo), f(v_hi)
    first = abs(f_hi - f_lo)
    for _ in range(REFINEMENTS):
        v_mid = math.sqrt(v_lo * v_hi)
        f_mid = f(v_mid)
        if abs(f_mid - f_lo) >= abs(f_hi - f_mid):
            v_hi, f_hi = v_mid, f_mid
        else:
            v_lo, f_lo = v_mid, f_mid
    return first, abs(f_hi - f_lo), math.log(v_hi / v_lo)


@pytest.mark.parametrize("step", GRID_STEPS)
@pytest.mark.parametrize(
    "name", ["MoveJ z100 -> SpotL", "MoveL z50 -> MoveL", "MoveJ z100 -> MoveJ z50 -> MoveAbsJ"]
)
def test_duration_non_increasing_and_continuous_in_v_tcp(robot, kin, name, step):
    program = _programs(kin)[name]
    vs = V_GRID[::step]
    d = np.array([_duration(kin, robot, program, v) for v in vs])
    rise = np.diff(d) / d[:-1]  # v grows along the grid
    assert np.max(rise) <= D_RTOL, f"{name}: duration rises by {np.max(rise):.2%} at v = " + (
        f"{vs[int(np.argmax(rise))]:.4f} m/s"
    )
    # d(v1) v1 <= d(v2) v2: the duration never falls faster than 1/v (see the module doc)
    dv = d * vs
    fall = (dv[:-1] - dv[1:]) / dv[:-1]
    k = int(np.argmax(fall))
    assert fall[k] <= D_RTOL, (
        f"{name}: d falls faster than 1/v between v = {vs[k]:.4f} and {vs[k + 1]:.4f} "
        f"m/s: {d[k]:.4f} -> {d[k + 1]:.4f} s"
    )
    # continuity: refine the interval whose change stands out most from its neighbours'
    k = _most_step_like(d)
    first, last, width = _refined_change(
        lambda v: _duration(kin, robot, program, v), vs[k], vs[k + 1]
    )
    # elasticity <= 1: a continuous d changes by at most width·d over the last interval
    # (plus the D_RTOL resolution); a step keeps its size
    bound = (width + D_RTOL) * d[k]
    assert last <= bound, (
        f"{name}: duration step {first:.4f} s near v = {vs[k]:.4f} m/s still {last:.4f} s "
        f"after {REFINEMENTS} halvings (continuous: <= {bound:.4f} s)"
    )


@pytest.mark.parametrize("step", [8, pytest.param(2, marks=pytest.mark.slow)])
@pytest.mark.parametrize("name", ["MoveJ z100 -> SpotL", "MoveL z50 -> MoveL"])
def test_energy_continuous_in_v_tcp(robot, kin, name, step):
    program = _programs(kin)[name]
    vs = V_GRID[::step]  # 25 speeds (slow: 100): each energy needs a sampled plan and the chain
    e = np.array([_energy(robot, program, v) for v in vs])
    assert np.all(np.isfinite(e)) and np.all(e > 0.0)
    k = _most_step_like(e)
    first, last, width = _refined_change(lambda v: _energy(robot, program, v), vs[k], vs[k + 1])
    # A move slowed uniformly by c changes each energy term as c^p, p in [-3, 1] (inertial
    # copper loss ∝ τ²·t ∝ c⁻³, kinetic c⁻², viscous friction c⁻¹, holding and idle c¹), so a
    # continuous E changes by at most 3·width·E over the last interval; plus 0.2 % of E: the
    # chain integrates 1 kHz samples, and one sample more (1 ms) adds about P·1 ms, 0.1-0.2 %
    # of these moves' energy. A step keeps its size (R4.op00 before: 120 J, 4.9 %).
    bound = (3.0 * width + 2e-3) * e[k]
    assert last <= bound, (
        f"{name}: energy step {first:.1f} J near v = {vs[k]:.4f} m/s still {last:.1f} J "
        f"after {REFINEMENTS} halvings (continuous: <= {bound:.1f} J)"
    )
