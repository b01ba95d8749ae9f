"""Record and compare the planner's durations, to show that speed work changes no plan.

    python scripts/check_planner_identical.py record planner_ref.json   # before the change
    python scripts/check_planner_identical.py compare planner_ref.json  # after it

Cases: every move operation of Station A (r1-r4, IRB 6640, from the joint configuration
``PipelineEvaluator.prepare`` starts it at) at three settings (its programmed speed data;
v_tcp × 0.6; AccSet 50 %), each whole cycle, and three seeded random programs on the UR5
and on the UR10 (the generator of tests/robots/motion/test_torque_limits.py, seed 7) at
v_tcp × 1 and × 0.6 of each move. Per case: the timeline's total duration and each
instruction's duration (exact floats, from ``plan_timeline``, no sampling), and q(t) sampled
at 50 Hz (its SHA-256, and the samples themselves for a tolerant comparison).

``compare`` prints every case whose durations moved by more than ``--rtol`` (1e-9 relative:
what pure speed work must keep), the largest relative change, and how many totals became
slower or faster. Exit 0: identical; 3: changed, but no move slower by more than 0.1 % (an
algorithmic change may shorten a move, never lengthen it by more); 1: a case new, reshaped or
slower by more than 0.1 %.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

STATION_A = ROOT / "assets" / "stations" / "station_a"
#: q(t) sampling rate of a case's fingerprint [Hz] (coarse: the durations are the check; the
#: samples show that the motion between them is the same too)
Q_RATE_HZ = 50.0
#: the v_tcp factor of the second setting of every case
SLOW = 0.6
#: AccSet of the third setting of a Station A operation [%]
ACC = 50.0


def _plan(robot, instructions, start_q, settings, weld_time_s):
    """(total duration [s], per-entry durations [s], q at Q_RATE_HZ) of one plan."""
    from robots.model.kinematics import build_kinematics
    from robots.motion.load import loaded_robot
    from robots.motion.planner import plan_timeline

    robot = loaded_robot(robot, instructions)
    kin = build_kinematics(robot)
    tl, _ = plan_timeline(kin, robot, list(instructions), start_q, settings, weld_time_s)
    starts = [*tl.entry_starts, tl.t]
    durations = [float(starts[k + 1] - starts[k]) for k in range(len(tl.entries))]
    t = np.arange(int(tl.t * Q_RATE_HZ) + 1) / Q_RATE_HZ
    q = np.empty((len(t), kin.dof))
    for k, (t0, piece, _) in enumerate(tl.pieces):
        t1 = tl.pieces[k + 1][0] if k + 1 < len(tl.pieces) else np.inf
        m = (t >= t0) & (t < t1)
        if np.any(m):
            q[m] = piece.evaluate(np.minimum(t[m] - t0, piece.duration_s))[0]
    return float(tl.t), durations, q


def _record(case: str, result) -> dict:
    total, durations, q = result
    return {
        "case": case,
        "total_s": total,
        "durations_s": durations,
        "q_sha256": hashlib.sha256(np.ascontiguousarray(q).tobytes()).hexdigest(),
        "q": q.tolist(),
    }


def _speed_scaled(instructions, factor: float):
    from robots.rapid.program import MoveInstruction

    return [
        replace(i, speed=replace(i.speed, v_tcp_m_s=i.speed.v_tcp_m_s * factor, name=None))
        if isinstance(i, MoveInstruction)
        else i
        for i in instructions
    ]


def station_a_cases(modules: list[str]):
    from robots.motion import MotionSettings
    from robots.rapid import parse_file
    from sigfit import operations
    from sigfit.pipeline import PipelineEvaluator

    ev = PipelineEvaluator("irb6640")
    for name in modules:
        prog = parse_file(STATION_A / f"{name}.mod")
        yield (
            f"{name} cycle",
            lambda prog=prog: _plan(
                ev.robot, prog.instructions, _cycle_start(prog, ev.robot), MotionSettings(), 1.4
            ),
        )
        ops = operations(prog)
        contexts = ev.prepare(prog, ops)
        for op, q0 in zip(ops, contexts, strict=True):
            for par, value in (
                ("v_tcp", op.reference_value("v_tcp")),
                ("v_tcp", SLOW * op.reference_value("v_tcp")),
                ("acc", ACC),
            ):
                ins, settings = op.with_parameter(par, value)
                yield (
                    f"{op.operation_id} {par}={value:.6g}",
                    lambda ins=ins, settings=settings, q0=q0: _plan(
                        ev.robot, ins, q0, settings, 0.0
                    ),
                )


def _cycle_start(prog, robot):
    from robots.motion import start_of_cycle

    return start_of_cycle(prog, robot)


def ur_cases():
    from robots import load_robot
    from robots.model.kinematics import build_kinematics
    from robots.motion import MotionSettings
    from tests.robots.motion.test_torque_limits import CASES, random_program

    for name in ("ur5", "ur10"):
        robot = load_robot(name)
        kin = build_kinematics(robot)
        tool, base = CASES[name]
        rng = np.random.default_rng(7)
        for k in range(3):
            ins = random_program(kin, tool, base, rng)
            for factor in (1.0, SLOW):
                scaled = _speed_scaled(ins, factor)
                yield (
                    f"{name} random{k} v x{factor:g}",
                    lambda s=scaled, b=base, r=robot: _plan(r, s, b, MotionSettings(), 1.4),
                )


def run_cases(modules: list[str], ur: bool) -> list[dict]:
    out = []
    groups = [station_a_cases(modules)] + ([ur_cases()] if ur else [])
    t0 = time.perf_counter()
    for gen in groups:
        for case, fn in gen:
            out.append(_record(case, fn()))
            print(f"{time.perf_counter() - t0:7.1f} s  {case}", file=sys.stderr, flush=True)
    return out


def compare(before: list[dict], now: list[dict], rtol: float) -> int:
    old = {r["case"]: r for r in before}
    bad, worst, n_slower, n_faster, n_same_q = 0, 0.0, 0, 0, 0
    worst_slow, worst_fast, worst_q = 0.0, 0.0, 0.0
    for r in now:
        b = old.get(r["case"])
        if b is None:
            print(f"NEW       {r['case']}")
            bad += 1
            continue
        d0 = np.array([b["total_s"], *b["durations_s"]])
        d1 = np.array([r["total_s"], *r["durations_s"]])
        if d0.shape != d1.shape:
            print(f"DIFFERENT {r['case']}: {len(d0)} vs {len(d1)} entries")
            bad += 1
            continue
        rel = (d1 - d0) / np.maximum(np.abs(d0), 1e-9)
        worst = max(worst, float(np.max(np.abs(rel))))
        worst_slow = max(worst_slow, float(np.max(rel)))
        worst_fast = min(worst_fast, float(np.min(rel)))
        n_slower += int(rel[0] > rtol)
        n_faster += int(rel[0] < -rtol)
        n_same_q += r["q_sha256"] == b["q_sha256"]
        q0, q1 = np.array(b["q"]), np.array(r["q"])
        if q0.shape == q1.shape and q0.size:
            worst_q = max(worst_q, float(np.max(np.abs(q1 - q0))))
        if float(np.max(np.abs(rel))) > rtol:
            print(
                f"{'SLOWER' if rel[0] > 0 else 'CHANGED':9s} {r['case']}: total "
                f"{b['total_s']:.9f} -> {r['total_s']:.9f} s ({100 * rel[0]:+.4f} %), worst "
                f"entry {100 * float(rel[np.argmax(np.abs(rel))]):+.4f} %"
            )
        if not np.all(np.isfinite(rel)) or float(np.max(rel)) > 1e-3:
            bad += 1  # slower by more than 0.1 %: never allowed
    missing = set(old) - {r["case"] for r in now}
    print(
        f"{len(now)} cases ({len(missing)} of the record not run); largest relative duration "
        f"change {worst:.3g} (slower {worst_slow:+.3g}, faster {worst_fast:+.3g}); totals "
        f"slower {n_slower}, faster {n_faster}; q samples bit-identical in {n_same_q}, "
        f"largest |dq| {worst_q:.3g} rad"
    )
    if bad:
        print(f"FAIL: {bad} cases new, reshaped or slower by > 0.1 %")
        return 1
    if worst > rtol:
        print(f"durations changed by more than {rtol:g} relative, none slower by > 0.1 %")
        return 3
    print(f"durations identical to {rtol:g} relative")
    return 0


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("record", "compare"))
    parser.add_argument("path", type=Path)
    parser.add_argument("--modules", nargs="+", default=["r1", "r2", "r3", "r4"])
    parser.add_argument("--no-ur", action="store_true", help="Station A only")
    parser.add_argument("--rtol", type=float, default=1e-9)
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    now = run_cases(args.modules, not args.no_ur)
    wall = time.perf_counter() - t0
    if args.mode == "record":
        args.path.write_text(json.dumps(now) + "\n")
        print(f"recorded {len(now)} cases in {args.path} ({wall:.0f} s)")
        return 0
    print(f"planned {len(now)} cases in {wall:.0f} s")
    return compare(json.loads(args.path.read_text()), now, args.rtol)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
