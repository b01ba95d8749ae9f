"""Search MoveL routes on which the grid time law finds no law (the section-law fallback).

    python scripts/search_grid_collapse.py [--retract 0.55] [--limit N]

Route family (the spot-welding gun of Station A backing out of one flange opening and
entering the next, issue 12's regeneration): for every ordered pair of spot points (W_i,
W_j) of Station A's modules (r1-r4, IRB 6640, in each robot's base frame), from rest at
W_i: MoveL R_i (``--retract`` m back along the gun's electrode axis, the tool z axis), z100;
MoveL V (the midpoint of R_i and A_j, raised by ``--lift`` m), z100; MoveL A_j (``--retract``
m out of W_j along its axis), z100; MoveL W_j, fine; every MoveL at the speed of the
module's first fly-by MoveL (v2500; the SpotL's own v100 would make the last 0.55 m a
crawl that hides the rest). A second family puts a
short line between two z100 corners: W_i → A_i → A_i + ``short`` · (A_j − A_i)/|A_j − A_i|
→ A_j → W_j for ``short`` in --shorts [m].

Prints each route that falls back (time_law warns MotionFallbackWarning) and each on which
the grid law needed its outer retry (``jerk_law._passes(..., outer=True)``), with its
duration; then the counts. No randomness: the pairs are taken in file order.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import robots.motion.jerk_law as jerk_law  # noqa: E402
from robots import load_robot  # noqa: E402
from robots.errors import MotionFallbackWarning, RobotsError  # noqa: E402
from robots.model.kinematics import build_kinematics  # noqa: E402
from robots.motion import MotionSettings, frame_matrix  # noqa: E402
from robots.motion.joint_path import move_target_q  # noqa: E402
from robots.motion.load import loaded_robot  # noqa: E402
from robots.motion.planner import plan_timeline  # noqa: E402
from robots.rapid import parse_file  # noqa: E402
from robots.rapid.program import Frame, RobTarget  # noqa: E402

STATION_A = ROOT / "assets" / "stations" / "station_a"


def _shifted(target: RobTarget, offset_m: np.ndarray, name: str) -> RobTarget:
    """``target`` moved by ``offset_m`` (base frame) with its orientation and configuration."""
    pos = tuple(float(v) for v in np.asarray(target.frame.position_m) + offset_m)
    return replace(target, frame=Frame(pos, target.frame.orientation_wxyz), name=name)


def _axis(target: RobTarget) -> np.ndarray:
    """The gun's electrode axis (tool z) of ``target`` in the base frame."""
    return frame_matrix(target.frame)[:3, 2]


def routes(spots, speed, zone, retract_m: float, lift_m: float, shorts):
    """(label, start spot, instructions) of both families for every ordered pair of spots."""
    for i, wi in enumerate(spots):
        for j, wj in enumerate(spots):
            if i == j:
                continue
            ti, tj = wi.target, wj.target
            r_i = _shifted(ti, -retract_m * _axis(ti), "R")
            a_j = _shifted(tj, -retract_m * _axis(tj), "A")
            mid = 0.5 * (np.asarray(r_i.frame.position_m) + np.asarray(a_j.frame.position_m))
            v = _shifted(r_i, mid - np.asarray(r_i.frame.position_m) + [0, 0, lift_m], "V")

            def fly(*targets, wj=wj):
                return [
                    replace(wj, kind="MoveL", spot=None, speed=speed, zone=zone, target=t)
                    for t in targets
                ]

            stop = replace(fly(tj)[0], zone=wj.zone)
            yield f"{ti.name}->{tj.name} back/cross/enter", wi, [*fly(r_i, v, a_j), stop]
            a_i = _shifted(ti, -retract_m * _axis(ti), "Ai")
            pa, pb = np.asarray(a_i.frame.position_m), np.asarray(a_j.frame.position_m)
            gap = float(np.linalg.norm(pb - pa))
            for short in shorts:
                if gap > 2.5 * short:
                    b = _shifted(a_i, short * (pb - pa) / gap, "B")
                    label = f"{ti.name}->{tj.name} short {short:g} m"
                    yield label, wi, [*fly(a_i, b, a_j), stop]


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modules", nargs="+", default=["r1", "r2", "r3", "r4"])
    parser.add_argument("--retract", type=float, default=0.55, help="[m]")
    parser.add_argument("--lift", type=float, default=0.0, help="[m]")
    parser.add_argument("--shorts", type=float, nargs="*", default=[0.05, 0.15], help="[m]")
    parser.add_argument("--limit", type=int, default=0, help="routes per module (0: all)")
    args = parser.parse_args(argv)
    robot0 = load_robot("irb6640")
    kin = build_kinematics(robot0)
    counts = {"planned": 0, "fallback": 0, "retried": 0, "error": 0, "crash": 0}
    retries = []
    real_passes = jerk_law._passes

    def counting(*args, **kwargs):
        retries.append(kwargs.get("outer", False))
        return real_passes(*args, **kwargs)

    jerk_law._passes = counting
    for mod in args.modules:
        program = parse_file(STATION_A / f"{mod}.mod", vmax_m_s=robot0.max_tcp_speed_m_s)
        moves = program.moves
        fly_by = next(m for m in moves if m.kind == "MoveL" and not m.zone.finep)
        spots = [m for m in moves if m.kind == "SpotL"]
        robot = loaded_robot(robot0, moves)
        for k, (label, wi, ins) in enumerate(
            routes(spots, fly_by.speed, fly_by.zone, args.retract, args.lift, args.shorts)
        ):
            if args.limit and k >= args.limit:
                break
            retries.clear()
            try:
                q0 = move_target_q(kin, wi, None)
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always", MotionFallbackWarning)
                    tl, _ = plan_timeline(kin, robot, ins, q0, MotionSettings(), 0.0)
            except (RobotsError, np.linalg.LinAlgError) as e:
                # LinAlgError: a planner failure (not a user-facing error), counted apart
                counts["error" if isinstance(e, RobotsError) else "crash"] += 1
                print(f"{mod} {label}: {type(e).__name__}: {str(e)[:120]}")
                continue
            counts["planned"] += 1
            fell = [w for w in caught if issubclass(w.category, MotionFallbackWarning)]
            starts = [*tl.entry_starts, tl.t]
            durations = [round(starts[k + 1] - starts[k], 3) for k in range(len(ins))]
            if any(retries):
                counts["retried"] += 1
                print(f"{mod} {label}: outer retry, total {tl.t:.3f} s, per move {durations}")
            if fell:
                counts["fallback"] += 1
                print(f"{mod} {label}: FALLBACK total {tl.t:.3f} s, per move {durations}")
                for w in fell:
                    print(f"    {str(w.message)[:160]}")
            sys.stdout.flush()
    print(counts)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
