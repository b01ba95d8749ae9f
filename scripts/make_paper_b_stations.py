"""Generate the stochastic stations B1–B3 (thesis §4.2, Paper B) as station files.

    python scripts/make_paper_b_stations.py --physics [-o assets/stations]
    python scripts/make_paper_b_stations.py [-o assets/stations]

``--physics`` writes ``station_b1.json`` … ``station_b3.json``, the three Paper B stations of
``esig experiment paper-b``, from Station B (``assets/stations/station_b.json``: its moves and
their signatures from esig's own motion and energy chain, ``scripts/make_station_b.py``);
see :func:`physics_station` and ``assets/stations/paper_b.md``. Without it, the synthetic
``b1.json`` … ``b3.json`` below (small fixtures of the tests since the physics stations
replaced them in the experiment).

Paper B's three stations are not public. These stand-ins copy what the thesis says of them:
four IRB6640 spot-welding robots, about 20 operations each (moves alternating with welds),
four shared zones, welds E_i ~ U(1.25, 1.55) s, moves deterministic with exp2 signatures, and
less slack than Station A — the makespan is set mostly by one or two robots (Fig. 4.5).

Every number below is a design choice written here once; nothing is tuned to reproduce the
thesis's 9, 11 and 18 % (the generator was fixed before the experiment was run):

- Welds per robot (``WELDS``): B1 has two equally loaded critical robots and two nearly as
  loaded; B2 one critical robot, one close and two with some slack; B3 one critical robot
  and three with clear slack. More slack on the non-critical robots is expected to give
  more energy reduction, as for Robots 3 and 4 of Station A (§4.1).
- Moves: d̲ ~ U(0.6, 1.4) s. Signature g(d) = ψ1·exp(ψ2·d) + ψ3·exp(ψ4·d) (3.1) built from
  three draws per move: the energy of the fastest setting E(d̲) ~ U(2, 4) kJ·(d̲/1 s), the
  saving at 1.5·d̲ ~ U(6, 23) %, and a fixed split: 25 % of E(d̲) in the rising term with
  ψ4 = 0.5 1/s (the part that grows with time: holding torque, friction). These ranges
  stand for fits of IRB6640 moves (a fast move of about 1 s costs 2–4 kJ; 1.5× slower
  saves 6–23 %); they are drawn rather than fitted so that B1–B3 do not depend on a sigfit
  library and its robot models. The signature is valid on
  [d̲, 2·d̲] (the sweep range of a v_tcp sweep down to half speed).
- Zones: Z1 (R1, R2), Z2 (R2, R3), Z3 (R3, R4), Z4 (R4, R1). Each robot holds each of its
  two zones over two consecutive welds (move in, weld, move, weld); the first block starts
  at a weld drawn in the first half of the program, the second in the second half.
- Deadline in the file: t_d,0, the 99.5 % quantile of the unoptimised makespan (all
  d = d̲, zone orders of the minimum expected makespan), from 10⁵ Monte Carlo cycles with
  seed 0 — as the experiment recomputes it (stations.apps.paper_b.initial_deadline_s).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

import numpy as np

from stations.apps.paper_b import initial_deadline_s
from stations.formats.station_file import load_station, save_station
from stations.model.energy import Exp2Signature
from stations.model.schedule import evaluate_schedule
from stations.model.station import Operation, Station
from stations.model.stochastic import UniformDuration
from stations.optimize.cpsat import minimum_makespan_orders

SEEDS = {"b1": 101, "b2": 102, "b3": 103}
WELDS = {"b1": (10, 10, 9, 9), "b2": (10, 9, 8, 7), "b3": (10, 8, 7, 6)}
ROBOTS = ("R1", "R2", "R3", "R4")
ZONES_OF = {"R1": ("Z1", "Z4"), "R2": ("Z1", "Z2"), "R3": ("Z2", "Z3"), "R4": ("Z3", "Z4")}
WELD_TIME = UniformDuration(1.25, 1.55)  # thesis §4.2: E_i ~ U(1.25, 1.55) s
RISING_FRACTION = 0.25  # share of E(d̲) in the rising term (design choice, see docstring)
RISING_RATE_PER_S = 0.5  # ψ4 [1/s] (design choice)


def move_signature(d_min_s: float, fast_energy_j: float, saving_at_1_5: float) -> Exp2Signature:
    """ψ with g(d̲) = E, g(1.5·d̲) = (1 − saving)·E and 25 % of E in the rising term.

    With A = 0.75·E, B = 0.25·E, b = ψ4: g(d) = A·exp(−a(d − d̲)) + B·exp(b(d − d̲)), so
    ψ1 = A·exp(a·d̲), ψ2 = −a, ψ3 = B·exp(−b·d̲), ψ4 = b, and a follows from the saving.
    """
    b = RISING_RATE_PER_S
    rising = RISING_FRACTION * fast_energy_j
    falling = fast_energy_j - rising
    remaining = fast_energy_j * (1.0 - saving_at_1_5) - rising * math.exp(0.5 * b * d_min_s)
    a = -2.0 / d_min_s * math.log(remaining / falling)
    psi = (falling * math.exp(a * d_min_s), -a, rising * math.exp(-b * d_min_s), b)
    return Exp2Signature(psi, d_min_s, 2.0 * d_min_s)


def make_station(name: str) -> Station:
    rng = np.random.default_rng(SEEDS[name])
    operations: list[Operation] = []
    for robot, n_welds in zip(ROBOTS, WELDS[name], strict=True):
        first, second = ZONES_OF[robot]
        start_1 = int(rng.integers(1, n_welds // 2 - 1))
        start_2 = int(rng.integers(max(n_welds // 2, start_1 + 3), n_welds - 1))
        zone_of_weld = {start_1: first, start_1 + 1: first, start_2: second, start_2 + 1: second}
        for k in range(n_welds + 1):  # n_welds moves in, one move home
            d_min = float(rng.uniform(0.6, 1.4))
            energy = float(rng.uniform(2000.0, 4000.0)) * d_min
            saving = float(rng.uniform(0.06, 0.23))
            zone = zone_of_weld.get(k)
            operations.append(
                Operation(
                    f"{robot}_m{k}",
                    robot,
                    "move",
                    round(d_min, 3),
                    None,
                    move_signature(round(d_min, 3), energy, saving),
                    (zone,) if zone else (),
                )
            )
            if k < n_welds:
                operations.append(
                    Operation(
                        f"{robot}_w{k}",
                        robot,
                        "process",
                        0.0,
                        None,
                        None,
                        (zone,) if zone else (),
                        WELD_TIME,
                    )
                )
    zones = ("Z1", "Z2", "Z3", "Z4")
    station = Station(name.upper(), 100.0, 0.99, ROBOTS, zones, tuple(operations))
    t_d0 = initial_deadline_s(station, n_samples=100_000, seed=0)
    return station.with_deadline(round(t_d0, 3))


#: Welds each robot of Station B leaves out, per station, by the robots' rank in Station B
#: (latest to end first): the deficits of :data:`WELDS` (its largest count minus each robot's,
#: B1 0, 0, 1, 1; B2 0, 1, 2, 3; B3 0, 2, 3, 4), the slack pattern designed for B1–B3 above,
#: applied to Station B's robots as they are. Fixed before any run (paper_b.md).
SKIPPED_BY_RANK = {name: tuple(max(w) - n for n in w) for name, w in WELDS.items()}


def robot_end_times_s(station: Station) -> dict[str, float]:
    """When each robot ends at every d_i = d̲_i, welds at their mean, in the zone orders of
    the minimum expected makespan [s] (the schedule Fig. 4.5 shows)."""
    sched = evaluate_schedule(station, {}, minimum_makespan_orders(station), deadline_s=None)
    return {
        r: max(sched.completions_s[station.operations[k].id] for k in seq)
        for r, seq in station.robot_sequences.items()
    }


def physics_station(station_b: Station, name: str) -> Station:
    """Paper B's station ``name`` from Station B's physics.

    Every move of Station B is kept with its signature (from esig's chain); every weld is
    E_i ~ U(1.25, 1.55) s, d = 0 (thesis §4.2); the robot of rank r (by when it ends in
    Station B) leaves out ``SKIPPED_BY_RANK[name][r]`` welds, its last ones outside the shared
    zones: the spots another station of the line welds. The robot still stops at the spot
    (the programmed fine point), so each move and its signature stay exactly as swept; the
    robot's cycle is the weld shorter. t_d,0 as for the synthetic stations.
    """
    ends = robot_end_times_s(station_b)
    ranked = sorted(station_b.robots, key=lambda r: -ends[r])
    skip = dict(zip(ranked, SKIPPED_BY_RANK[name], strict=True))
    dropped = set()
    for robot, n in skip.items():
        free = [
            op.id
            for op in station_b.operations
            if op.robot == robot and op.kind == "process" and not op.zones
        ]
        dropped.update(free[len(free) - n :] if n else [])
    ops = tuple(
        dataclasses.replace(op, d_min_s=0.0, stochastic=WELD_TIME) if op.kind == "process" else op
        for op in station_b.operations
        if op.id not in dropped
    )
    station = dataclasses.replace(
        station_b, name=name.upper(), gamma=0.99, operations=ops, deadline_s=100.0
    )
    t_d0 = initial_deadline_s(station, n_samples=100_000, seed=0)
    return station.with_deadline(round(t_d0, 3))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--out", default="assets/stations", type=Path)
    parser.add_argument("--physics", action="store_true", help="station_b1..3 from Station B")
    args = parser.parse_args()
    if args.physics:
        source = args.out / "station_b.json"
        station_b = load_station(source)
        for name in SEEDS:
            station = physics_station(station_b, name)
            path = save_station(
                station,
                args.out / f"station_{name}.json",
                command="python scripts/make_paper_b_stations.py --physics",
                source=source.name,
                skipped_welds_by_rank=list(SKIPPED_BY_RANK[name]),
                description="Paper B station from Station B's physics, see "
                "assets/stations/paper_b.md",
            )
            n_welds = sum(op.kind == "process" for op in station.operations)
            print(f"{path}: {n_welds} welds, t_d,0 = {station.deadline_s:.3f} s")
        return
    for name in SEEDS:
        station = make_station(name)
        path = save_station(
            station,
            args.out / f"{name}.json",
            generator="scripts/make_paper_b_stations.py",
            seed=SEEDS[name],
            description="Paper B stand-in, see assets/stations/paper_b.md",
        )
        print(f"{path}: {len(station.operations)} operations, t_d,0 = {station.deadline_s:.3f} s")


if __name__ == "__main__":
    main()
