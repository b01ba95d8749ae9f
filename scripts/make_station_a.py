"""Write Station A: four IRB 6640 spot-welding robots around a car body (thesis §4.1, Fig. 4.1).

Every target is made by forward kinematics from a joint configuration (weld and via points
chosen, approach, retract and entry points solved by closed-form IK for a pose backed off along
the electrode axis), so it is reachable and its confdata is right by construction; the script
then parses the written modules back and checks every robtarget with the inverse kinematics
(same joints within 1e-3 rad).

    python scripts/make_station_a.py [--out assets/stations/station_a]
    python scripts/make_station_a.py --signals [--out assets/stations/station_a_signals]

Writes ``r1.mod`` … ``r4.mod``, ``station.json`` and ``README.md`` (``station_a_readme.py``:
tables generated from the data below). Deterministic: no randomness. ``--signals`` writes the
same station with the zone interlock as cells often write it, in digital signals instead of
the AllocateZone / ReleaseZone PROCs: each robot sets its occupancy output ``do<R>_<Z>`` while
it is in zone Z and, before it enters, waits until every other robot of the zone has its
output at 0, read as the input ``di<R>_<Z>`` (an I/O cross-connection that ``station.json``'s
``signals`` maps; ``stations/rapid_io/signals.py`` has the rule).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import station_a_readme

# --------------------------------------------------------------------------------------------
# The cell (cell frame: x along the car towards its front, z up, origin on the floor under
# the car's centre). Dimensions of a mid-size car body in white on a skid (estimated: a
# 4.6 m x 1.8 m x 1.4 m body, sills 0.4 m above the floor on the skid).
# --------------------------------------------------------------------------------------------
CAR_BODY_BOX_M = {"x": (-2.3, 2.3), "y": (-0.9, 0.9), "z": (0.4, 1.8)}

# Offsets of the approach and retract points from a weld along the gun's electrode axis (the
# TCP's z axis, ABB's approach direction) [m], estimated: the open gun's electrode stroke
# plus a clearance over the flange edge (100-150 mm) before the SpotL closes on the sheet; the
# retract clears the flange the spots lie on before the gun moves across.
APPROACH_OFFSET_M = 0.12
RETRACT_OFFSET_M = 0.30

# Speed and zone data as in the thesis' example program (L125-L132): fly-by MoveL v2500 z100
# to the approach points, SpotL v100 onto the spot.
SPEED_AIR = "v2500"
ZONE_AIR = "z100"
SPEED_WELD = "v100"
# Weld times per spotdata prog_no [s]: the thesis' welds are U(1.25, 1.55) s (mean 1.4 s,
# §4.2); four timer programs spread over that range.
WELD_TIME_BY_PROG_NO_S = {1: 1.30, 2: 1.40, 3: 1.45, 4: 1.50}


@dataclass(frozen=True)
class Group:
    """A cluster of neighbouring spot welds on one flange, entered through via points.

    Attributes:
        label: what is welded (for the README).
        center_deg: joint configuration of the first weld [deg].
        step_deg: joint increment from one weld to the next [deg].
        n_welds: number of welds.
        prog_no: spotdata program (sets the weld time).
        zone: the shared zone the group lies in, or None.
        vias_deg: joint configurations of the fly-by points between the previous group's
            retract point and this group's first approach point [deg], in order: the path
            out of one opening of the body and into the next (estimated clearances).
    """

    label: str
    center_deg: tuple[float, ...]
    step_deg: tuple[float, ...]
    n_welds: int
    prog_no: int
    zone: str | None = None
    vias_deg: tuple[tuple[float, ...], ...] = ()


@dataclass(frozen=True)
class RobotPlan:
    name: str
    base_xy_m: tuple[float, float]
    yaw_deg: float
    home_deg: tuple[float, ...]
    groups: tuple[Group, ...]
    allocate_after_flyby: bool = False  # AllocateZone after the first fly-by point (read ahead)
    # Reach-in distance [m]: when set, the gun leaves every group this far back along the
    # electrode axis (instead of RETRACT_OFFSET_M) and enters the next group from an entry
    # point this far in front of its first spot, so it crosses between the body's openings
    # clear of the flanges (None: Station B's cell, retract only).
    reach_in_m: float | None = None


def _mirror(q: tuple[float, ...]) -> tuple[float, ...]:
    """Mirror a configuration about the robot's x-z plane (axis 1, 4, 6 change sign)."""
    return (-q[0], q[1], q[2], -q[3], q[4], -q[5])


def _add(q, dq, k=1.0):
    return tuple(a + k * b for a, b in zip(q, dq, strict=True))


# The left robots face −y (yaw −90°): their base +y is the car's front. The right robots face
# +y (yaw +90°): their base +y is the car's rear, so their configurations are the mirror
# images of the left ones. Axis 5 stays well away from 0 (wrist singularity); axes 1, 4 and 6
# stay off quadrant boundaries (multiples of 90°), where confdata is ambiguous.
_HOME = (0.0, -15.0, 10.0, 0.0, 50.0, 0.0)
# Weld locations of a left front robot (R1's base frame) [deg]. The others reuse them: R2 (the
# right front robot) as mirror images, R3 (left rear, facing the car from the other end of
# its side) mirrored about its x-z plane, R4 (right rear) as they are.
_SILL = (3.0, 30.0, 0.0, 10.0, 60.0, 20.0)
_WHEEL_HOUSE = (35.0, 45.0, -20.0, 25.0, 55.0, 40.0)
_FRONT = (18.0, 40.0, -35.0, 15.0, 55.0, 30.0)
_HINGE_PILLAR = (25.0, 42.0, -12.0, 20.0, 55.0, 30.0)
_ROOF = (12.0, 15.0, -30.0, 10.0, 60.0, 20.0)
_HEADER = (22.0, 12.0, -40.0, 15.0, 60.0, 25.0)
_BPILLAR = (-20.0, 40.0, -35.0, -15.0, 55.0, -25.0)
_REAR_SILL = (-10.0, 38.0, -8.0, 10.0, 55.0, 15.0)

# Arm back and up [deg] (axes 2, 3) at the via point between two weld locations, from the
# joint midpoint of the two: the gun leaves one opening of the body before it crosses to the
# next (estimated clearance: about 0.3 m at 2 m reach).
VIA_BACK_DEG = (-20.0, 10.0)


def via_between(q_from: tuple[float, ...], q_to: tuple[float, ...]) -> tuple[float, ...]:
    """The via point between two weld locations: the joint midpoint, the arm pulled back by
    VIA_BACK_DEG."""
    mid = [0.5 * (a + b) for a, b in zip(q_from, q_to, strict=True)]
    mid[1] += VIA_BACK_DEG[0]
    mid[2] += VIA_BACK_DEG[1]
    for j in (0, 3, 5):
        # Axes 1, 4 and 6 stay 5° off quadrant boundaries, where confdata is ambiguous.
        boundary = 90.0 * round(mid[j] / 90.0)
        if abs(mid[j] - boundary) < 5.0:
            mid[j] = boundary + math.copysign(5.0, mid[j] - boundary or 1.0)
    return tuple(round(v, 3) for v in mid)


def _route(*groups: tuple) -> tuple[Group, ...]:
    """Groups from (label, first weld, step, n_welds, prog_no, zone) rows, in welding order,
    each entered through the via point from the previous location (the first from home)."""
    out = []
    previous = _HOME
    for label, center, step, n_welds, prog_no, zone in groups:
        out.append(
            Group(label, center, step, n_welds, prog_no, zone, (via_between(previous, center),))
        )
        previous = _add(center, step, n_welds - 1)
    return tuple(out)


_X1 = (6.0, 0, 0, 0, 0, 0)  # neighbouring spots along a flange: axis 1 steps [deg]
_Z1 = (0, 0, -5.0, 0, 0, 0)  # down a pillar: axis 3 steps [deg]
_M = _mirror
_MX1 = _mirror(_X1)

# Weld locations added for the regenerated Station A (issue 12), R1's base frame [deg]: the
# far end of a front robot's reach along the body, where it meets the rear robot at the
# B-pillar (zone Z3: the roof rail over the B-pillar and the sill under it), the roof rail
# over the front door, and the floor's seat cross member, reached through the door opening.
_ROOF_OVER_BPILLAR = (-40.0, 15.0, -30.0, 10.0, 60.0, 20.0)
_SILL_UNDER_BPILLAR = (-40.0, 45.0, -20.0, 10.0, 55.0, 15.0)
_ROOF_OVER_DOOR = (-20.0, 15.0, -30.0, 10.0, 60.0, 20.0)
_FLOOR = (-20.0, 45.0, -20.0, 10.0, 55.0, 15.0)

# Reach-in distance of Station A's robots [m], estimated: a 150 kg C-gun's open jaw is about
# 0.3 m deep, and it must back out of a flange by that plus the flange's own height (0.1-0.2 m)
# and a clearance before it can turn towards the next opening of the body.
REACH_IN_M = 0.55

# The plans. Thesis §4.1 (L313, Fig. 4.1): a cycle of about one minute and about 20
# operations per robot, so about 4.6 s per move between welds of 1.4 s: a robot's welds lie
# far apart, not in short runs along one flange. Each robot here welds one spot (two on the
# B-pillar) at each of several locations spread over its whole reach (both ends along the
# body, roof rail and header as well as sill and floor), visited so that consecutive
# locations are far apart (high after low, front after rear), as a respot sequence that
# shares the body with three other robots does; the gun reaches in and out of every
# location (REACH_IN_M). R1 and R2 (front) weld 13 spots each and are near-critical; R3 and
# R4 (rear) weld 9 and 8 over the same spread, so they have much slack but long, fast moves
# (Fig. 4.1). Every location near a B-pillar (roof rail, pillar, sill) lies in that side's
# B-pillar zone, held for the whole run of such locations; R1 takes Z1 early and Z3 last, R2
# Z4 early and Z1 last, R3 Z3 first, R4 Z4 last, so the front robots rarely wait.
_R = (0, 0, 5.0, 0, 0, 0)  # up a pillar: axis 3 steps [deg]
PLANS = (
    RobotPlan(
        "R1",
        (1.2, 2.4),
        -90.0,
        _HOME,
        reach_in_m=REACH_IN_M,
        groups=_route(
            ("left front door sill", _SILL, _X1, 1, 1, None),
            ("left roof front header", _HEADER, _X1, 1, 2, None),
            ("left front floor, seat cross member", _FLOOR, _X1, 1, 1, None),
            ("left A-pillar / roof rail", _ROOF, _X1, 1, 3, None),
            ("left rocker panel", _REAR_SILL, _X1, 1, 1, None),
            ("front cross member, left half", _FRONT, _X1, 2, 2, "Z1"),
            ("left roof rail over the front door", _ROOF_OVER_DOOR, _X1, 1, 3, None),
            ("left hinge pillar", _HINGE_PILLAR, _X1, 1, 3, None),
            ("left roof rail over the B-pillar", _ROOF_OVER_BPILLAR, _X1, 1, 3, "Z3"),
            ("left B-pillar, upper", _BPILLAR, _Z1, 2, 4, "Z3"),
            ("left sill under the B-pillar", _SILL_UNDER_BPILLAR, _X1, 1, 1, "Z3"),
        ),
    ),
    RobotPlan(
        "R2",
        (1.2, -2.4),
        90.0,
        _HOME,
        reach_in_m=REACH_IN_M,
        groups=_route(
            ("right front door sill", _M(_SILL), _MX1, 1, 1, None),
            ("right sill under the B-pillar", _M(_SILL_UNDER_BPILLAR), _MX1, 1, 1, "Z4"),
            ("right B-pillar, upper", _M(_BPILLAR), _Z1, 2, 4, "Z4"),
            ("right roof rail over the B-pillar", _M(_ROOF_OVER_BPILLAR), _MX1, 1, 3, "Z4"),
            ("right hinge pillar", _M(_HINGE_PILLAR), _MX1, 1, 3, None),
            ("right roof rail over the front door", _M(_ROOF_OVER_DOOR), _MX1, 1, 3, None),
            ("right rocker panel", _M(_REAR_SILL), _MX1, 1, 1, None),
            ("right roof front header", _M(_HEADER), _MX1, 1, 2, None),
            ("right front floor, seat cross member", _M(_FLOOR), _MX1, 1, 1, None),
            ("right A-pillar / roof rail", _M(_ROOF), _MX1, 1, 3, None),
            ("front cross member, right half", _M(_FRONT), _MX1, 2, 2, "Z1"),
        ),
        allocate_after_flyby=True,
    ),
    RobotPlan(
        "R3",
        (-1.2, 2.4),
        -90.0,
        _HOME,
        reach_in_m=REACH_IN_M,
        groups=_route(
            ("left sill under the B-pillar", _M(_SILL_UNDER_BPILLAR), _MX1, 1, 1, "Z3"),
            ("left B-pillar, lower", _M(_BPILLAR), _R, 2, 4, "Z3"),
            ("left roof rail over the B-pillar", _M(_ROOF_OVER_BPILLAR), _MX1, 1, 3, "Z3"),
            ("left rear door sill", _M(_SILL), _MX1, 1, 1, None),
            ("left roof rear header", _M(_HEADER), _MX1, 1, 2, None),
            ("left rear quarter panel", _M(_HINGE_PILLAR), _MX1, 1, 3, None),
            ("left rear floor, seat cross member", _M(_FLOOR), _MX1, 1, 1, None),
            ("rear cross member, left half", _M(_FRONT), _MX1, 1, 2, "Z2"),
        ),
    ),
    RobotPlan(
        "R4",
        (-1.2, -2.4),
        90.0,
        _HOME,
        reach_in_m=REACH_IN_M,
        groups=_route(
            ("right rear door sill", _SILL, _X1, 1, 1, None),
            ("right C-pillar / roof rail", _ROOF, _X1, 1, 3, None),
            ("rear cross member, right half", _FRONT, _X1, 1, 2, "Z2"),
            ("right roof rear header", _HEADER, _X1, 1, 2, None),
            ("right rear quarter panel", _HINGE_PILLAR, _X1, 1, 3, None),
            ("right roof rail over the B-pillar", _ROOF_OVER_BPILLAR, _X1, 1, 3, "Z4"),
            ("right B-pillar, lower", _BPILLAR, _R, 2, 4, "Z4"),
        ),
        allocate_after_flyby=True,
    ),
)

ZONES = {
    "Z1": "front end: the front cross member, reached by R1 and R2",
    "Z2": "rear end: the rear cross member, reached by R3 and R4",
    "Z3": "left B-pillar, roof rail to sill, where R1 and R3 meet",
    "Z4": "right B-pillar, roof rail to sill, where R2 and R4 meet",
}


# --------------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------------


def quaternion_wxyz(R: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of a rotation matrix, w ≥ 0 (RAPID's q1 first)."""
    import pinocchio as pin

    q = pin.Quaternion(R)  # coeffs (x, y, z, w)
    x, y, z, w = (float(v) for v in q.coeffs())
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (w / n, x / n, y / n, z / n)


def cell_from_base(plan: RobotPlan, p_base: np.ndarray) -> np.ndarray:
    c, s = math.cos(math.radians(plan.yaw_deg)), math.sin(math.radians(plan.yaw_deg))
    return np.array(
        [
            plan.base_xy_m[0] + c * p_base[0] - s * p_base[1],
            plan.base_xy_m[1] + s * p_base[0] + c * p_base[1],
            p_base[2],
        ]
    )


@dataclass(frozen=True)
class Point:
    name: str
    q_deg: tuple[float, ...]
    role: str  # "approach", "weld", "retract", "via", "entry"
    group: Group | None = None


def backed_off(robot, q_deg: tuple[float, ...], distance_m: float) -> tuple[float, ...]:
    """The configuration with the TCP ``distance_m`` back along its z axis (the electrode
    axis) from where ``q_deg`` puts it, same orientation and confdata (closed-form IK)."""
    from robots.model.kinematics import build_kinematics, inverse_kinematics

    q = np.radians(q_deg)
    pose = robot.tcp_pose(q)
    pose[:3, 3] -= distance_m * pose[:3, 2]
    conf = build_kinematics(robot).configuration(q)
    q_off = inverse_kinematics(robot, pose, conf=conf, q_near=q)
    return tuple(round(float(v), 3) for v in np.degrees(q_off))


def points_of(plan: RobotPlan, robot) -> list[tuple[Group, list[Point], list[Point], Point]]:
    """Per group: its via (and entry) points, its (approach, weld) pairs in order, and its
    retract point."""
    out = []
    for g_index, g in enumerate(plan.groups, start=1):
        tag = f"p{plan.name}_G{g_index}"
        vias = [Point(f"{tag}_V{k + 1}", v, "via", g) for k, v in enumerate(g.vias_deg)]
        if plan.reach_in_m is not None:
            entry = backed_off(robot, g.center_deg, plan.reach_in_m)
            vias.append(Point(f"{tag}_E", entry, "entry", g))
        pairs = []
        for k in range(g.n_welds):
            q_weld = _add(g.center_deg, g.step_deg, k)
            weld = Point(f"{tag}_W{k + 1}", q_weld, "weld", g)
            approach = Point(
                f"{tag}_A{k + 1}", backed_off(robot, q_weld, APPROACH_OFFSET_M), "approach", g
            )
            pairs += [approach, weld]
        last = pairs[-1].q_deg
        out_m = RETRACT_OFFSET_M if plan.reach_in_m is None else plan.reach_in_m
        retract = Point(f"{tag}_R", backed_off(robot, last, out_m), "retract", g)
        out.append((g, vias, pairs, retract))
    return out


# --------------------------------------------------------------------------------------------
# RAPID text
# --------------------------------------------------------------------------------------------


def _num(v: float, digits: int) -> str:
    s = f"{v:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def robtarget_text(pose: np.ndarray, conf: tuple[int, int, int, int]) -> str:
    x, y, z = (1000.0 * pose[:3, 3]).tolist()
    q = quaternion_wxyz(pose[:3, :3])
    return (
        f"[[{_num(x, 2)},{_num(y, 2)},{_num(z, 2)}],"
        f"[{','.join(_num(c, 6) for c in q)}],"
        f"[{','.join(str(int(c)) for c in conf)}],"
        "[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]]"
    )


def tooldata_text(tool) -> str:
    T = tool.transform_flange_to_tcp
    x, y, z = (1000.0 * T[:3, 3]).tolist()
    q = quaternion_wxyz(T[:3, :3])
    cog = (1000.0 * np.asarray(tool.com_flange_m)).tolist()
    ix, iy, iz = np.diag(tool.inertia_com_flange_kgm2).tolist()
    return (
        f"[TRUE,[[{_num(x, 1)},{_num(y, 1)},{_num(z, 1)}],[{','.join(_num(c, 6) for c in q)}]],"
        f"[{_num(tool.mass_kg, 1)},[{','.join(_num(c, 1) for c in cog)}],[1,0,0,0],"
        f"{_num(ix, 2)},{_num(iy, 2)},{_num(iz, 2)}]]"
    )


INTERLOCK_COMMENT = {
    False: "    ! AllocateZone/ReleaseZone are the cell's interlock PROCs (not in this module).",
    True: "    ! Zone interlock by occupancy signals do<R>_<Z> (read by the others as di<R>_<Z>).",
}


def zone_users(zone: str) -> list[str]:
    """The robots that weld in ``zone``, in station order."""
    return [p.name for p in PLANS if any(g.zone == zone for g in p.groups)]


def occupancy_output(robot: str, zone: str) -> str:
    """The output robot ``robot`` sets while it holds ``zone`` (--signals)."""
    return f"do{robot}_{zone}"


def occupancy_input(robot: str, zone: str) -> str:
    """The name the other robots read robot ``robot``'s occupancy output under (--signals)."""
    return f"di{robot}_{zone}"


def take_zone(plan: RobotPlan, zone: str, signals: bool) -> list[str]:
    """The lines that take ``zone``: AllocateZone, or the signal interlock."""
    if not signals:
        return [f"        AllocateZone {zone};"]
    waits = [
        f"        WaitUntil DInput({occupancy_input(other, zone)}) = 0;"
        for other in zone_users(zone)
        if other != plan.name
    ]
    return [*waits, f"        SetDO {occupancy_output(plan.name, zone)}, 1;"]


def free_zone(plan: RobotPlan, zone: str, signals: bool) -> list[str]:
    """The lines that free ``zone``: ReleaseZone, or resetting the occupancy output."""
    if not signals:
        return [f"        ReleaseZone {zone};"]
    return [f"        SetDO {occupancy_output(plan.name, zone)}, 0;"]


def module_text(plan: RobotPlan, robot, kin, signals: bool = False) -> tuple[str, list[dict]]:
    """The RAPID module of one robot and a record of every target (for the README/checks)."""
    records = []
    decl = []
    body = []
    module = f"StationA_{plan.name}"

    def target(p: Point) -> str:
        q = np.radians(p.q_deg)
        pose = robot.tcp_pose(q)
        conf = kin.configuration(q)
        decl.append(f"    CONST robtarget {p.name} := {robtarget_text(pose, conf)};")
        records.append(
            {
                "name": p.name,
                "q_deg": list(p.q_deg),
                "role": p.role,
                "group": p.group.label if p.group else None,
                "zone": p.group.zone if p.group else None,
                "base_xyz_m": pose[:3, 3].round(4).tolist(),
                "cell_xyz_m": cell_from_base(plan, pose[:3, 3]).round(4).tolist(),
            }
        )
        return p.name

    groups = points_of(plan, robot)
    body.append("    PROC main()")
    air = f"{SPEED_AIR}, {ZONE_AIR}, tGun"
    zone_of = [g.zone for g, *_ in groups] + [None]
    for k, (g, vias, pairs, _) in enumerate(groups):
        # A run of consecutive groups in one zone holds it throughout: taken before the
        # first, freed after the last (one zone block, not one per group).
        take = g.zone if g.zone and (k == 0 or zone_of[k - 1] != g.zone) else None
        body.append(f"        ! --- {g.label}" + (f" (zone {g.zone})" if g.zone else ""))
        if take and not plan.allocate_after_flyby:
            body += take_zone(plan, take, signals)
        # Out of the previous group's flange, through the via points, to the first approach.
        fly_by = ([groups[k - 1][3]] if k > 0 else []) + vias
        for n, p in enumerate(fly_by):
            body.append(f"        MoveL {target(p)}, {air};")
            if n == 0 and take and plan.allocate_after_flyby:
                # Read ahead: executes when this move operation starts (stations/rapid_io).
                body += take_zone(plan, take, signals)
        for n in range(0, len(pairs), 2):
            approach, weld = pairs[n], pairs[n + 1]
            body.append(f"        MoveL {target(approach)}, {air};")
            if n == 0 and not fly_by and take and plan.allocate_after_flyby:
                body += take_zone(plan, take, signals)
            body.append(f"        SpotL {target(weld)}, {SPEED_WELD}, spot{g.prog_no}, tGun;")
        if g.zone and zone_of[k + 1] != g.zone:
            # After the last weld (a stop point), as in the thesis' example program.
            body += free_zone(plan, g.zone, signals)
    body.append(f"        MoveL {target(groups[-1][3])}, {air};")
    home = ",".join(_num(v, 3) for v in plan.home_deg)
    body.append(f"        MoveAbsJ jHome, {SPEED_AIR}, fine, tGun;")
    body.append("    ENDPROC")
    spot_decl = [
        f"    CONST spotdata spot{n} := [{n},3500,2,0.5];  ! weld timer program {n}: "
        f"{WELD_TIME_BY_PROG_NO_S[n]:.2f} s (station.json)"
        for n in sorted({g.prog_no for g in plan.groups})
    ]
    text = "\n".join(
        [
            f"MODULE {module}",
            f"    ! Station A, robot {plan.name}: IRB 6640 with a 150 kg spot gun.",
            "    ! Generated by scripts/make_station_a.py (targets by forward kinematics).",
            INTERLOCK_COMMENT[signals],
            f"    PERS tooldata tGun := {tooldata_text(robot.tool)};",
            *spot_decl,
            f"    CONST jointtarget jHome := [[{home}],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];",
            *decl,
            *body,
            "ENDMODULE",
            "",
        ]
    )
    return text, records


# --------------------------------------------------------------------------------------------
# Check with the inverse kinematics
# --------------------------------------------------------------------------------------------


def verify_module(path: Path, robot, records: list[dict]) -> float:
    """Parse ``path`` back and solve every robtarget's IK with its confdata.

    Returns the largest joint difference from the design configuration [rad].

    Raises:
        SystemExit: a target whose IK fails or lands on another configuration.
    """
    from robots.model.kinematics import inverse_kinematics
    from robots.rapid import parse_file
    from robots.rapid.program import MoveInstruction, RobTarget

    program = parse_file(path)
    design = {r["name"]: np.radians(r["q_deg"]) for r in records}
    worst = 0.0
    for ins in program.instructions:
        if not isinstance(ins, MoveInstruction) or not isinstance(ins.target, RobTarget):
            continue
        t = ins.target
        pose = np.eye(4)
        w, x, y, z = t.frame.orientation_wxyz
        import pinocchio as pin

        pose[:3, :3] = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
        pose[:3, 3] = t.frame.position_m
        q = inverse_kinematics(robot, pose, conf=t.conf)
        err = float(np.max(np.abs(q - design[t.name])))
        # Targets are written with 0.01 mm and 1e-6 quaternion digits: the IK may move the
        # joints by about 1e-5 rad, never by a branch (which would be > 0.1 rad).
        if err > 1e-3:
            raise SystemExit(
                f"{path}: {t.name}: IK gives {np.degrees(q).round(3)} deg, "
                f"design {np.degrees(design[t.name]).round(3)} deg"
            )
        worst = max(worst, err)
    return worst


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="folder (default assets/stations/station_a[_signals])")
    parser.add_argument(
        "--signals",
        action="store_true",
        help="the zone interlock in digital signals instead of AllocateZone/ReleaseZone",
    )
    args = parser.parse_args()
    stations_dir = Path(__file__).resolve().parents[1] / "assets" / "stations"
    default = "station_a_signals" if args.signals else "station_a"
    args.out = args.out or str(stations_dir / default)
    from robots import load_robot
    from robots.model.kinematics import build_kinematics

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    robot = load_robot("irb6640")
    kin = build_kinematics(robot)
    all_records = {}
    for plan in PLANS:
        text, records = module_text(plan, robot, kin, args.signals)
        path = out / f"{plan.name.lower()}.mod"
        path.write_text(text)
        worst = verify_module(path, robot, records)
        all_records[plan.name] = records
        print(f"{path}: {len(records)} targets, IK within {worst:.1e} rad of the design")
    station = {
        "schema": "esig.rapid_station/1",
        "name": "station_a",
        "comment": "Station A (thesis §4.1 type): see README.md. No deadline: the unoptimised "
        "makespan is used.",
        "weld_time_s": {
            "default": None,
            "by_prog_no": {str(k): v for k, v in WELD_TIME_BY_PROG_NO_S.items()},
        },
        "robots": [
            {
                "name": p.name,
                "model": "irb6640",
                "module": f"{p.name.lower()}.mod",
                "base": {"position_m": [p.base_xy_m[0], p.base_xy_m[1], 0.0], "yaw_deg": p.yaw_deg},
            }
            for p in PLANS
        ],
    }
    if args.signals:
        station["name"] = "station_a_signals"
        station["comment"] = (
            "Station A with its zone interlock in digital signals (scripts/make_station_a.py "
            "--signals): the same station as station_a."
        )
        station["signals"] = {
            name: entry
            for z in ZONES
            for r in zone_users(z)
            for name, entry in (
                (occupancy_output(r, z), {"zone": z}),
                (occupancy_input(r, z), {"robot": r, "signal": occupancy_output(r, z)}),
            )
        }
    (out / "station.json").write_text(json.dumps(station, indent=2) + "\n")
    this = sys.modules[__name__]
    (out / "README.md").write_text(
        station_a_readme.signals_readme_text(this)
        if args.signals
        else station_a_readme.readme_text(this, all_records)
    )
    print(f"wrote {out / 'station.json'} and {out / 'README.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
