"""Write Station B: Paper B's type of station from physics (thesis §4.2, Fig. 4.5): the cell,
robots, guns, zones and weld locations of Station A, with the welds spread so that every robot
is near-critical — less slack than Station A, whose R3 and R4 finish 11 and 16 s early.

    python scripts/make_station_b.py [--out assets/stations/station_b]

Station A's geometry and writer are reused (``scripts/make_station_a.py``: targets by forward
kinematics from joint configurations, confdata by construction, every robtarget checked by
the inverse kinematics after writing), on Station A's plans as they were before its
regeneration for issue 12 (:data:`BASE_PLANS`, kept here so that Station B stays as it was
swept; "Station A" below means that cell). What differs, a design choice written here once and
made before any optimisation run:

- R1 and R2 (front) keep Station A's 12 welds each; R3 welds 11 and R4 13 (Station A: 10 and
  9) by more spots on the same flanges: R3 one more on the rear cross member, R4 one more on
  its sill, cross member, wheel house and C-pillar (same step along the flange as Station A's
  neighbouring spots). Reason: Fig. 4.5 / paper_b.md, "the makespan is set mostly by one or
  two robots" with the others close behind. With the moves as programmed and the
  controllers' interlock, R1–R4 end at 43.27, 43.45, 43.65 and 43.03 s on the MoveL grid law
  (Station A: R3 and R4 7.8 and 11.7 s before its end); under the earlier section law they
  ended at 57.4, 57.6, 57.8 and 56.4 s (Station A's R3 and R4 11 and 16 s early) and R3 at 12
  welds would have ended at 61.5 s, alone critical. The faster moves shortened every robot's
  cycle alike (the welds' timer times are unchanged), so the design stands as it was made.

Writes ``r1.mod`` … ``r4.mod``, ``station.json`` and ``README.md``. Deterministic.

    python scripts/make_station_b.py --library LIB --station-file assets/stations/station_b.json

turns the modules and their signature library (the sweep of ``esig demo``:
``stations.apps.paper_c.station_library``, run first when LIB does not exist, resumable from its
journal) into a station file for ``esig experiment paper-b`` and the lines: the signatures from
physics, every weld given the stochastic part :data:`WELD_SPREAD` (Paper B's spread), the
deadline the controllers' interlock makespan. The committed ``assets/stations/station_b.json``
was made with ``--library out/station_b_library.h5 --workers 2`` (the command is in its
provenance; 9 min on 2 cores shared with three other jobs, on the MoveL grid law).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import make_station_a as a

#: Stochastic part of every weld [s]: U(−0.15, 0.15), the 0.3 s width of Paper B's welds
#: (U(1.25, 1.55) s, thesis §4.2) centred on the timer program's weld time.
WELD_SPREAD = {"dist": "uniform", "low": -0.15, "high": 0.15}

#: Welds per group of R3 and R4, in BASE_PLANS' group order (R1 and R2 unchanged).
N_WELDS = {"R3": (2, 2, 3, 2, 1, 1), "R4": (3, 3, 2, 3, 2)}


#: The cell Station B was derived from: Station A's plans as they were before its regeneration
#: for the torque-limited motion (issue 12; a 43.4 s cycle on the MoveL grid law, 19-25
#: operations per robot). Kept here, on Station A's unchanged geometry helpers (home, weld
#: locations, via points, writer), so that Station B's modules stay byte-identical while
#: Station A gets new plans (its signatures, B1-B3 and line_b were swept from them).
# In that cell, R1 and R2 (front) weld the most and are near-critical; R3 less and R4 least,
# so the slack is spread unevenly as in thesis Fig. 4.1. R1 takes Z1 early and Z3 late; R2
# takes Z4 early and Z1 last; R3 takes Z3 first, R4 takes Z4 last, so the front robots rarely
# wait.
BASE_PLANS = (
    a.RobotPlan(
        "R1",
        (1.2, 2.4),
        -90.0,
        a._HOME,
        a._route(
            ("left front door sill", a._SILL, a._X1, 2, 1, None),
            ("left front wheel house", a._WHEEL_HOUSE, a._X1, 1, 1, None),
            ("front cross member, left half", a._FRONT, a._X1, 2, 2, "Z1"),
            ("left hinge pillar", a._HINGE_PILLAR, a._X1, 1, 3, None),
            ("left A-pillar / roof rail", a._ROOF, a._X1, 2, 3, None),
            ("left roof front header", a._HEADER, a._X1, 1, 2, None),
            ("left B-pillar, upper", a._BPILLAR, a._Z1, 2, 4, "Z3"),
            ("left rocker panel", a._REAR_SILL, (-6.0, 0, 0, 0, 0, 0), 1, 1, None),
        ),
    ),
    a.RobotPlan(
        "R2",
        (1.2, -2.4),
        90.0,
        a._HOME,
        a._route(
            ("right front door sill", a._M(a._SILL), a._MX1, 2, 1, None),
            ("right B-pillar, upper", a._M(a._BPILLAR), a._Z1, 2, 4, "Z4"),
            ("right rocker panel", a._M(a._REAR_SILL), a._X1, 1, 1, None),
            ("right hinge pillar", a._M(a._HINGE_PILLAR), a._MX1, 1, 3, None),
            ("right A-pillar / roof rail", a._M(a._ROOF), a._MX1, 2, 3, None),
            ("right roof front header", a._M(a._HEADER), a._MX1, 1, 2, None),
            ("right front wheel house", a._M(a._WHEEL_HOUSE), a._MX1, 1, 1, None),
            ("front cross member, right half", a._M(a._FRONT), a._MX1, 2, 2, "Z1"),
        ),
        allocate_after_flyby=True,
    ),
    a.RobotPlan(
        "R3",
        (-1.2, 2.4),
        -90.0,
        a._HOME,
        a._route(
            ("left B-pillar, lower", a._M(a._BPILLAR), (0, 0, 5.0, 0, 0, 0), 2, 4, "Z3"),
            ("left rear door sill", a._M(a._REAR_SILL), a._MX1, 2, 1, None),
            ("rear cross member, left half", a._M(a._FRONT), a._MX1, 2, 2, "Z2"),
            ("left C-pillar / roof rail", a._M(a._ROOF), a._MX1, 2, 3, None),
            ("left rear wheel house", a._M(a._WHEEL_HOUSE), a._MX1, 1, 1, None),
            ("left rear quarter panel", a._M(a._HINGE_PILLAR), a._MX1, 1, 3, None),
        ),
    ),
    a.RobotPlan(
        "R4",
        (-1.2, -2.4),
        90.0,
        a._HOME,
        a._route(
            ("right rear door sill", a._M(a._REAR_SILL), a._X1, 2, 1, None),
            ("rear cross member, right half", a._FRONT, a._X1, 2, 2, "Z2"),
            ("right rear wheel house", a._WHEEL_HOUSE, a._X1, 1, 1, None),
            ("right C-pillar / roof rail", a._ROOF, a._X1, 2, 3, None),
            ("right B-pillar, lower", a._BPILLAR, (0, 0, 4.0, 0, 0, 0), 2, 4, "Z4"),
        ),
        allocate_after_flyby=True,
    ),
)


def plans_b() -> tuple:
    """BASE_PLANS with R3's and R4's groups given N_WELDS spots."""
    out = []
    for plan in BASE_PLANS:
        if plan.name in N_WELDS:
            groups = tuple(
                dataclasses.replace(g, n_welds=n)
                for g, n in zip(plan.groups, N_WELDS[plan.name], strict=True)
            )
            plan = dataclasses.replace(plan, groups=groups)
        out.append(plan)
    return tuple(out)


def readme_text(plans, counts: dict[str, int]) -> str:
    rows = "\n".join(
        f"| {p.name} | {counts[p.name]} | {sum(g.n_welds for g in p.groups)} | "
        f"{', '.join(f'{g.label} ({g.n_welds})' for g in p.groups)} |"
        for p in plans
    )
    return f"""# Station B: Paper B's type of station, from physics

Station A's cell (`../station_a/README.md`: cell frame, robot bases, 150 kg spot guns, zones
Z1–Z4, weld timer programs) with the welds spread so that every robot is near-critical, as
Paper B's stations are (thesis Fig. 4.5: less slack than Station A). Generated by
`scripts/make_station_b.py` (reusing `scripts/make_station_a.py`; do not edit the modules by
hand). Welds are deterministic in the modules (their timer programs); the line and Paper B
experiments add the stochastic part.

`../station_b.json` is this station as a station file, its moves' signatures from their sweep
through esig's motion and energy chain (`python scripts/make_station_b.py --library LIB
--station-file assets/stations/station_b.json`); Paper B's B1–B3 are made from it
(`../paper_b.md`).

| robot | targets | welds | groups (welds) |
|---|---|---|---|
{rows}
"""


def write_station_file(folder: Path, library: Path, path: Path, workers: int | None) -> int:
    """The station of ``folder`` with the library's signatures and stochastic welds.

    The library is swept first when ``library`` does not exist (resumable: an interrupted
    sweep continues from its journal when the same command is run again).
    """
    from stations.apps.paper_c import station_library
    from stations.formats.station_file import save_station
    from stations.model.stochastic import stochastic_from_dict
    from stations.rapid_io.build import load_rapid_station

    station_library(folder, library, workers=workers, progress=print)  # built unless present
    station = load_rapid_station(folder, library).station
    spread = stochastic_from_dict(WELD_SPREAD)
    ops = tuple(
        dataclasses.replace(op, stochastic=spread) if op.kind == "process" else op
        for op in station.operations
    )
    station = dataclasses.replace(station, name="StationB", operations=ops)
    save_station(
        station,
        path,
        command="python scripts/make_station_b.py " + " ".join(sys.argv[1:]),
        library=library.name,
        library_sweep="stations.apps.paper_c.station_library (the sweep of esig demo)",
        weld_spread=WELD_SPREAD,
    )
    timed = sum(op.is_timed for op in station.operations)
    print(f"{path}: {len(ops)} operations, {timed} with signatures, t_d {station.deadline_s:.3f} s")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out",
        default=str(Path(__file__).resolve().parents[1] / "assets" / "stations" / "station_b"),
    )
    parser.add_argument("--library", help="signature library of the written modules")
    parser.add_argument("--station-file", help="write the station file (needs --library)")
    parser.add_argument("--workers", type=int, default=None, help="sweep workers (default: CPUs)")
    args = parser.parse_args()
    if args.station_file:
        return write_station_file(
            Path(args.out), Path(args.library), Path(args.station_file), args.workers
        )
    from robots import load_robot
    from robots.model.kinematics import build_kinematics

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    robot = load_robot("irb6640")
    kin = build_kinematics(robot)
    plans = plans_b()
    counts = {}
    for plan in plans:
        text, records = a.module_text(plan, robot, kin)
        text = (
            text.replace(f"MODULE StationA_{plan.name}", f"MODULE StationB_{plan.name}")
            .replace("! Station A, robot", "! Station B, robot")
            .replace("scripts/make_station_a.py", "scripts/make_station_b.py")
        )
        path = out / f"{plan.name.lower()}.mod"
        path.write_text(text)
        worst = a.verify_module(path, robot, records)
        counts[plan.name] = len(records)
        print(f"{path}: {len(records)} targets, IK within {worst:.1e} rad of the design")
    station = {
        "schema": "esig.rapid_station/1",
        "name": "station_b",
        "comment": "Station B (thesis §4.2 type, Fig. 4.5): see README.md. No deadline: the "
        "unoptimised makespan is used.",
        "weld_time_s": {
            "default": None,
            "by_prog_no": {str(k): v for k, v in a.WELD_TIME_BY_PROG_NO_S.items()},
        },
        "robots": [
            {
                "name": p.name,
                "model": "irb6640",
                "module": f"{p.name.lower()}.mod",
                "base": {"position_m": [p.base_xy_m[0], p.base_xy_m[1], 0.0], "yaw_deg": p.yaw_deg},
            }
            for p in plans
        ],
    }
    (out / "station.json").write_text(json.dumps(station, indent=2) + "\n")
    (out / "README.md").write_text(readme_text(plans, counts))
    print(f"wrote {out / 'station.json'} and {out / 'README.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
