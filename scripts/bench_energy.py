"""Benchmark of the energy chain, in one run.

Prints
* the batched RNEA (robots.model.chain_dynamics) against Pinocchio's per-sample loop on 2000
  samples, and the `simulated` chain's energy run with each, as ratios of paired, interleaved
  timings (new, old, new, old, ...: the host's speed drifts between runs);
* the `simulated` chain's cost per sample (nominal RNEA + drives + 10 kHz DC link + data-set
  numbers) against a bare ``pinocchio.rnea`` loop over the same samples (goal: ratio <= 2);
* the MuJoCo plant's speed in multiples of real time on one core (goal: >= 200x), at the
  default 1 kHz servo and at 2 kHz.

Each timing is the best of several repeats of this process's CPU time
(``time.process_time``: one core's work, robust against other jobs on a shared machine).

    /tmp/venv/bin/python scripts/bench_energy.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

import robots.model.dynamics as dynamics
from robots import load_robot
from robots.energy.plant import PlantDeviations, ServoSettings, simulate_plant
from robots.energy.run import _chain_result, simulated_chain
from robots.model.chain_dynamics import chain_rnea
from robots.model.dynamics import _rnea_per_sample, inverse_dynamics
from robots.model.revolute_chain import revolute_chain
from robots.motion.joint_move import joint_moves

DEG = np.pi / 180.0


def best_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return min(times)


def paired_ratio(new, old, pairs: int) -> tuple[float, float, float]:
    """(median of new/old over interleaved pairs, best new, best old) of CPU times [s]."""
    ratios, t_new, t_old = [], [], []
    for _ in range(pairs):
        t0 = time.process_time()
        new()
        t1 = time.process_time()
        old()
        t2 = time.process_time()
        t_new.append(t1 - t0)
        t_old.append(t2 - t1)
        ratios.append((t1 - t0) / (t2 - t1))
    return float(np.median(ratios)), min(t_new), min(t_old)


def bench_batched_rnea(robot, traj, pairs: int) -> None:
    """The batched RNEA against Pinocchio's loop: alone, and in a `simulated` energy run."""
    model = robot.pin_model
    chain = revolute_chain(model)
    q, qd, qdd = (a[:2000] for a in (traj.q, traj.qd, traj.qdd))
    ratio, t_new, t_old = paired_ratio(
        lambda: chain_rnea(chain, q, qd, qdd),
        lambda: _rnea_per_sample(model, q, qd, qdd),
        pairs,
    )
    print(
        f"RNEA, 2000 samples: batched {1e3 * t_new:.2f} ms, Pinocchio loop {1e3 * t_old:.2f} ms, "
        f"batched / loop {ratio:.2f} (median of {pairs} pairs)"
    )

    def energy_run() -> None:
        chain_trace, _ = simulated_chain(robot, traj)
        _chain_result("simulated", traj, chain_trace, robot.supply, [])

    def energy_run_loop() -> None:
        batched = dynamics.revolute_chain
        dynamics.revolute_chain = lambda model: None
        try:
            energy_run()
        finally:
            dynamics.revolute_chain = batched

    ratio, t_new, t_old = paired_ratio(energy_run, energy_run_loop, pairs)
    print(
        f"simulated energy run, {traj.n_samples} samples: batched RNEA {1e3 * t_new:.2f} ms, "
        f"Pinocchio loop {1e3 * t_old:.2f} ms, ratio {ratio:.2f} (median of {pairs} pairs)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()

    robot = load_robot("irb6640")
    q_a = DEG * np.array([-75.0, -10.0, 10.0, 0.0, -30.0, 0.0])
    q_b = DEG * np.array([75.0, 30.0, 60.0, 0.0, 30.0, 0.0])
    traj = joint_moves(robot, [q_a, q_b, q_a], hold_s=0.1)
    n = traj.n_samples
    model = robot.pin_model

    def bare_rnea() -> None:
        # the cheapest plain loop: rows by zip (indexing q[k] costs more), result discarded
        data = model.createData()
        rnea = pin.rnea
        for qk, vk, ak in zip(traj.q, traj.qd, traj.qdd, strict=True):
            rnea(model, data, qk, vk, ak)

    def simulated() -> None:
        chain, _ = simulated_chain(robot, traj)
        _chain_result("simulated", traj, chain, robot.supply, [])

    simulated()  # warm caches and imports
    bench_batched_rnea(robot, traj, pairs=3 * args.repeats)
    t_rnea = best_of(bare_rnea, args.repeats)
    t_sim = best_of(simulated, args.repeats)
    print(f"trajectory: {n} samples, {traj.duration_s:.2f} s (irb6640, spot gun, fast round trip)")
    print(f"bare pin.rnea loop          {1e6 * t_rnea / n:7.2f} us/sample")
    print(f"simulated chain             {1e6 * t_sim / n:7.2f} us/sample")
    print(f"simulated chain / bare rnea {t_sim / t_rnea:7.2f}  (goal <= 2)")

    ff = inverse_dynamics(robot, traj.q, traj.qd, traj.qdd).total_nm
    dev = PlantDeviations.sample(robot, 0)
    for rate in (1000.0, 2000.0):
        servo = ServoSettings(rate_hz=rate)
        simulate_plant(robot, traj, ff, dev, servo)
        t_plant = best_of(lambda s=servo: simulate_plant(robot, traj, ff, dev, s), args.repeats)
        print(
            f"MuJoCo plant, {rate / 1000:.0f} kHz servo    {traj.duration_s / t_plant:7.0f} x real "
            f"time  ({1e6 * t_plant / (traj.duration_s * rate):.2f} us/step; goal >= 200x)"
        )

    # the same plant on a real cycle (Station A R1, 40 s of spot welding moves): the fast round
    # trip above is its worst case, with the friction constraints active on every step
    from pathlib import Path

    from robots.motion import plan_program
    from robots.rapid import parse_file

    module = Path(__file__).resolve().parents[1] / "assets/stations/station_a/r1.mod"
    cycle = plan_program(parse_file(module), robot)
    ff = inverse_dynamics(robot, cycle.q, cycle.qd, cycle.qdd).total_nm
    servo = ServoSettings(rate_hz=1000.0)
    simulate_plant(robot, cycle, ff, dev, servo)
    t_plant = best_of(
        lambda: simulate_plant(robot, cycle, ff, dev, servo), max(1, args.repeats // 3)
    )
    print(
        f"MuJoCo plant, 1 kHz servo, Station A R1 cycle ({cycle.duration_s:.1f} s) "
        f"{cycle.duration_s / t_plant:7.0f} x real time  (goal >= 200x)"
    )


if __name__ == "__main__":
    main()
