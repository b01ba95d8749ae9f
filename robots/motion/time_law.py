"""The jerk-limited time law of a linear group's path parameter.

:func:`time_law` is the grid law of :mod:`robots.motion.jerk_law` (limits that vary along
the path); where it finds no law that passes its check, the law section by section with
constant limits per section (:func:`section_time_law`), and :data:`LAWS_USED` counts which
one each call got (reported by scripts/bench_motion.py and scripts/bench_motion_topp.py).
"""

from __future__ import annotations

import math
import warnings
from collections import Counter

import numpy as np

from robots.errors import MotionError, MotionFallbackWarning
from robots.memo import Memo
from robots.motion.jerk_law import grid_law
from robots.motion.joint_profile import ruckig_move
from robots.motion.linear_path import LinearPath
from robots.motion.move_limits import MoveLimits
from robots.motion.pieces import SProfile
from robots.motion.scurve import rest_to_rest_time
from robots.motion.section import (
    boundary_speeds,
    fourth_derivative,
    path_key,
    profile_stretch,
    section_profile,
)
from robots.motion.settings import (
    CORNER_APPROACH_M,
    DERIVATIVE_MARGIN,
    END_SECTION_SHARE,
    MIN_ZONE_M,
    TORQUE_CHECK_SHARE,
)
from robots.motion.topp import ToppLaw, limit_candidates, stretched_ladder, topp_law

#: How many time laws this process planned with each law: "grid" (jerk_law.grid_law) and
#: "sections" (the fallback, section_time_law). A counter for reports only; no result
#: depends on it.
LAWS_USED: Counter = Counter()

_ACC_FRACTIONS = np.array([1.0, 0.7, 0.5, 0.35, 0.25, 0.15, 0.1, 0.05])
_SPEED_FRACTIONS = 1.0 - np.arange(64) / 64.0


#: :func:`_section_limits` before the TCP limit, by (:func:`path_key`, section start, end):
#: the same at every setting of a v_tcp sweep, which changes only that limit.
_JOINT_LIMITED = Memo(20_000)


def _section_limits(
    d1: np.ndarray,
    d2: np.ndarray,
    d3: np.ndarray,
    v_path: float,
    length: float,
    lim: MoveLimits,
    torque_rows: tuple | None = None,
    key: tuple | None = None,
) -> tuple[float, float, float]:
    """Constant path limits (V, A, J) of a section that keep every joint inside its limits.

    From qd = q1 sd, qdd = q1 sdd + q2 sd^2 and qddd = q1 sddd + 3 q2 sd sdd + q3 sd^3
    (q1, q2, q3 the path derivatives dq/ds, d2q/ds2, d3q/ds3), at every sample of the
    section and for every joint: |q1| V <= v_max, |q1| A + |q2| V^2 <= a_max and
    |q1| J + 3 |q2| V A + |q3| V^3 <= j_max, sufficient for |sd| <= V, |sdd| <= A,
    |sddd| <= J. A higher V leaves less A, and a higher A less J, so (V*, A*, J*) minimise
    the rest-to-rest S-curve time over the section's length among 64 fractions of the
    joint-limited speed bound times 8 fractions of the acceleration left at that speed; the
    section then runs at min(V*, TCP/orientation limit) with A* and J*.

    The path torque bound (``torque_rows``: |a|, |b| and the room of :meth:`PathTorque.room`
    at the same samples, with the same 2 % on |a| and |b|) adds |a| A + |b| V^2 <= room, the
    same form as the joint acceleration rows, so these limits keep the torque bound too.

    Args:
        d1, d2, d3: q1, q2, q3 at the section's samples. Shape (n, dof).
        torque_rows: (|a|, |b|, room) at the samples, or None. Each shape (n, dof).
        key: what determines (V*, A*, J*) besides ``v_path`` (path, section), or None; given
            it, limits found before in this process are not searched again.
    """
    if key is not None:
        v, a, j = _JOINT_LIMITED.get(
            key, lambda: _section_limits(d1, d2, d3, math.inf, length, lim, torque_rows)
        )
        return min(v_path, v), a, j
    m1 = np.abs(d1) * DERIVATIVE_MARGIN
    m2 = np.abs(d2) * DERIVATIVE_MARGIN
    m3 = np.abs(d3) * DERIVATIVE_MARGIN
    moving = m1 > 1e-9
    inv_m1 = np.where(moving, 1.0 / np.where(moving, m1, 1.0), 0.0)
    with np.errstate(divide="ignore"):
        v_phys = float(np.min(np.where(moving, lim.max_velocity_rad_s * inv_m1, np.inf)))
        v_phys = min(
            v_phys,
            float(np.min(np.sqrt(lim.max_acceleration_rad_s2 / np.where(m2 > 0, m2, 1e-300)))),
        )
    if not math.isfinite(v_phys):
        v_phys = 1e3  # a section along which no joint moves: any path speed [m/s]
    if torque_rows is not None:
        t_a, t_b = (x * DERIVATIVE_MARGIN for x in torque_rows[:2])
        t_room = torque_rows[2] * TORQUE_CHECK_SHARE
        with np.errstate(divide="ignore"):
            v_phys = min(v_phys, float(np.min(np.sqrt(t_room / np.where(t_b > 0, t_b, 1e-300)))))
    v = v_phys * _SPEED_FRACTIONS  # (nv,)
    room_a = lim.max_acceleration_rad_s2 - m2[None] * (v * v)[:, None, None]  # (nv, n, dof)
    ok_v = np.all(room_a > 0.0, axis=(1, 2))
    a_top = np.min(np.where(moving[None], room_a * inv_m1[None], np.inf), axis=(1, 2))
    if torque_rows is not None:
        room_t = t_room[None] - t_b[None] * (v * v)[:, None, None]  # (nv, n, dof)
        ok_v &= np.all(room_t > 0.0, axis=(1, 2))
        with np.errstate(divide="ignore", invalid="ignore"):
            a_t = np.where(t_a[None] > 1e-12, room_t / t_a[None], np.inf)
        a_top = np.minimum(a_top, np.min(a_t, axis=(1, 2)))
    a = np.minimum(a_top, 1e3)[:, None] * _ACC_FRACTIONS[None]  # (nv, na)
    room_j = (
        lim.max_jerk_rad_s3
        - 3.0 * m2[None, None] * (v[:, None] * a)[:, :, None, None]
        - m3[None, None] * (v**3)[:, None, None, None]
    )  # (nv, na, n, dof)
    ok = ok_v[:, None] & np.all(room_j > 0.0, axis=(2, 3))
    j = np.minimum(
        np.min(np.where(moving[None, None], room_j * inv_m1[None, None], np.inf), axis=(2, 3)), 1e4
    )
    if not np.any(ok):
        raise MotionError("path section too curved in joint space for its limits")
    vv = np.broadcast_to(v[:, None], a.shape)
    t = np.where(
        ok, rest_to_rest_time(length, vv, np.where(ok, a, 1.0), np.where(ok, j, 1.0)), np.inf
    )
    k = np.unravel_index(int(np.argmin(t)), t.shape)  # first minimum: deterministic
    # A* and J* hold for every lower V too (the constraints only tighten as V grows), so a
    # lower TCP/orientation limit lowers V alone: durations fall monotonically with v_tcp.
    return min(v_path, float(vv[k])), float(a[k]), float(j[k])


#: Arrival fractions f of the highest path speed the line accepts at the corner's end that
#: start the search for the fastest joint→linear corner, and the golden-section steps that
#: then refine f inside the best bracket (each step shrinks it to 0.618; 5 steps: f to
#: ±0.05 of the bracket, the duration to second order in that, i.e. ~0.1 % of the corner).
#: Bisection steps on the feasibility edge between a section's accepted limits and faster
#: ones that failed (:func:`_faster_rungs`): the edge to 1/64 of their difference.
_EDGE_BISECTIONS = 6
_ARRIVAL_FRACTIONS = (0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0)
_GOLDEN_STEPS = 5


def lead_in_corner(
    kin,
    path: LinearPath,
    spline,
    derivs,
    lim: MoveLimits,
    state,
    radius: float,
    p_now: np.ndarray,
    p_eps: np.ndarray,
    label: str,
):
    """Corner from a joint move (moving, at its zone edge) onto the first line.

    The corner is a ruckig move from the current state to the point ``radius`` along the
    first line (the zone's far edge), arriving with path speed b0 and zero path
    acceleration; the line's time law then starts at b0. b0 is the speed f·v_cap asked of
    the line's time law (v_cap: the joint move's TCP speed at the zone edge, as path speed),
    lowered by the law where its first sections could not slow down from it; the arrival
    fraction f ∈ [0, 1] minimises the corner's time plus the line's: the best of f = 0, ⅓,
    ⅔, 1, then golden-section steps inside the bracket around it. f varies continuously with
    the speed data, so the hand-over speed and the move's duration do (the fixed set {1, ½,
    ¼, 0}·v used before made durations and energy step where its best member changed). A
    corner ruckig cannot plan counts as infinitely slow. Last, a ruckig move to the joint
    move's target at rest followed by the whole line (a fine point) competes, so a zone
    never makes the motion slower than a fine point would from the same state.

    Returns:
        (corner piece, time law of the path from the corner's end on).
    """
    q0 = spline(0.0)
    topp = _LAZY
    stop = (
        ruckig_move(kin, state, q0, lim, 0.0, label),
        time_law(kin, path, spline, derivs, lim, label, topp),
    )
    first_end = path.corner_spans()[0][0] if len(path.radii) else path.length
    if path.lengths[0] <= 2 * MIN_ZONE_M:
        return stop
    s0 = min(radius * path.ell[0] / path.lengths[0], 0.45 * first_end)
    v_tcp = float(np.linalg.norm(p_eps - p_now)) / 1e-6
    v_cap = v_tcp * path.ell[0] / path.lengths[0]
    d1, d2 = derivs[0], derivs[1]
    q_t = spline(s0)
    cache: dict = {}  # the grid law's LPs from s0, built once for every start speed
    fastest = time_law(kin, path, spline, derivs, lim, label, topp, s0, v_cap, cache)
    tried: dict[float, tuple] = {}

    def corner(f: float) -> float:
        """Corner + line time [s] asking the line for f·v_cap (inf if ruckig finds no corner)."""
        if f not in tried:
            profile = fastest if f == 1.0 else None
            if profile is None:
                profile = time_law(
                    kin, path, spline, derivs, lim, label, topp, s0, f * v_cap, cache
                )
            b0 = profile.v_start
            try:
                piece = ruckig_move(kin, state, q_t, lim, 0.0, label, d1(s0) * b0, d2(s0) * b0**2)
                tried[f] = (piece.duration_s + profile.duration_s, piece, profile)
            except MotionError:
                tried[f] = (math.inf, None, None)
        return tried[f][0]

    fs = list(_ARRIVAL_FRACTIONS)
    times = [corner(f) for f in fs]
    k = int(np.argmin(times))
    if math.isfinite(times[k]):
        lo, hi = fs[max(k - 1, 0)], fs[min(k + 1, len(fs) - 1)]
        g = (math.sqrt(5.0) - 1.0) / 2.0
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        for _ in range(_GOLDEN_STEPS):
            if corner(a) <= corner(b):
                hi, b = b, a
                a = hi - g * (hi - lo)
            else:
                lo, a = a, b
                b = lo + g * (hi - lo)
    t_best, piece, profile = min(tried.values(), key=lambda x: x[0])
    if t_best < stop[0].duration_s + stop[1].duration_s:
        return piece, profile
    return stop


#: ``topp`` of :func:`time_law` not yet computed: the fallback computes it when it needs it.
_LAZY = object()


def time_law(
    kin,
    path: LinearPath,
    spline,
    derivs,
    lim: MoveLimits,
    label: str,
    topp=_LAZY,
    s_start: float = 0.0,
    v_start: float = 0.0,
    cache: dict | None = None,
):
    """Jerk-limited time law of the path from ``s_start`` at path speed ``v_start`` (lowered
    where the law cannot slow down from it): the grid law (:func:`grid_law`), or where it
    finds none that passes its check, :func:`section_time_law` (counted in LAWS_USED, and
    warned as a :class:`robots.errors.MotionFallbackWarning` naming the move).
    ``topp``: the path's :func:`topp_law` if already computed (the fallback's proposals);
    ``cache``: :func:`grid_law`'s, for laws of one path from one ``s_start``."""
    law = grid_law(path, spline, derivs, lim, s_start, v_start, cache)
    if law is not None:
        LAWS_USED["grid"] += 1
        return law
    LAWS_USED["sections"] += 1
    if topp is _LAZY:
        topp = topp_law(path, spline, derivs, lim)
    law = section_time_law(kin, path, spline, derivs, lim, label, topp, s_start, v_start)
    warnings.warn(
        f"{label}: timed by the section law ({law.duration_s:.3f} s; the grid law found no "
        "jerk-limited law): within every limit, but possibly slower than a controller moves",
        MotionFallbackWarning,
        stacklevel=2,
    )
    return law


def section_time_law(
    kin,
    path: LinearPath,
    spline,
    derivs,
    lim: MoveLimits,
    label: str,
    topp: ToppLaw | None,
    s_start: float = 0.0,
    v_start: float = 0.0,
) -> SProfile:
    """Jerk-limited time law along the path, section by section (lines and corners).

    1. Sections: each line, each corner, and up to 30 mm of line next to each corner.
    2. Each section gets a ladder of constant path limits (V, A_up, A_down, J): proposals
       from the TOPP-RA time-optimal law of the path (:func:`topp_law`, :func:`limit_candidates`:
       its top speed and largest path acceleration/deceleration in the section, the jerk
       room left at that speed, and fractions of them), each checked from rest to rest and
       stretched in time until it holds (:func:`stretched_ladder`), fastest first; last the
       limits of :func:`_section_limits`, which hold for any s(t) inside them.
    3. Boundary speeds: the smaller of both sections' V, then a backward and a forward pass
       so that every section can make its speed change within its length; one ruckig 1-DoF
       profile per section (zero path acceleration at the boundaries, |s⃛| ≤ J exactly).
    4. Every section's profile (but one on its last rung) is checked against every joint's
       velocity, acceleration and jerk limit (:func:`profile_stretch`); a section that
       fails steps down its ladder, and 3.–4. repeat until every section passes.

    ``s_start``/``v_start``: the law may start on the path with a path speed (after a
    joint-move corner); ``v_start`` is lowered where the first sections could not slow down.
    ``topp``: the path's :func:`topp_law` (None where TOPP-RA found none: sound limits only).
    """
    bounds = _section_bounds(path, s_start)
    m = len(bounds) - 1
    lengths = np.diff(bounds)
    d4 = fourth_derivative(spline)
    memo = path_key(derivs, lim)
    ladders = []
    samples = []
    for k in range(m):
        ss = np.linspace(bounds[k], bounds[k + 1], 129)
        d1, d2, d3 = (d(ss) for d in derivs)
        v_path = float(np.min(path.speed_limit(ss)))
        rows = None if lim.torque is None else lim.torque.room(ss)
        try:
            v0, a0, j0 = _section_limits(
                d1, d2, d3, v_path, float(lengths[k]), lim, rows, (memo, bounds[k], bounds[k + 1])
            )
        except MotionError as e:
            raise MotionError(f"{label}: {e} at s = {bounds[k]:.4f}") from None
        safe = (v0, a0, a0, j0)
        samples.append(
            tuple(np.max(np.abs(d), axis=0) * DERIVATIVE_MARGIN for d in (d2, d3, d4(ss)))
        )
        ladders.append(
            stretched_ladder(
                limit_candidates(
                    d1, d2, d3, v_path, lim, safe, topp, bounds[k], bounds[k + 1], rows
                ),
                safe,
                float(lengths[k]),
                bounds[k],
                derivs,
                samples[k],
                lim,
                k,
                label,
                memo,
            )
        )
    rung = [0] * m
    checked: dict = {}
    while True:
        limits = [ladders[k][rung[k]][1] for k in range(m)]
        b = boundary_speeds(limits, lengths, v_start)
        sections = [
            section_profile(limits[k], b[k], b[k + 1], lengths[k], k, label) for k in range(m)
        ]
        failed = False
        for k in range(m):
            if rung[k] == len(ladders[k]) - 1:
                continue  # the sound limits: no check needed
            key = (limits[k], float(b[k]), float(b[k + 1]))
            if key not in checked:
                checked[key] = profile_stretch(
                    sections[k], bounds[k], derivs, samples[k], limits[k], lim, memo
                )
            stretch = checked[key]
            if stretch > 1.0:
                failed = True
                if math.isfinite(stretch) and stretch < 1.5:
                    _insert_stretched_rung(ladders[k], rung[k], stretch)
                rung[k] += 1
        if not failed:
            break
    sections, b = _faster_rungs(
        ladders, rung, lengths, v_start, bounds, derivs, samples, lim, checked, label, memo
    )
    t_starts = np.concatenate([[0.0], np.cumsum([float(s.duration) for s in sections])])
    return SProfile(bounds, t_starts, tuple(sections), v_start=float(b[0]))


def _faster_rungs(
    ladders, rung, lengths, v_start, bounds, derivs, samples, lim, checked, label, memo
) -> tuple[list, np.ndarray]:
    """The sections after a sweep over every other rung of each section.

    The ladder is ordered by rest-to-rest time, but between moving boundaries another rung
    can be faster (a softer acceleration with a higher deceleration, or a higher V that lets
    a moving start keep its speed), and taking the first rung that passes made the choice
    flip with the speed data (a line from a joint→linear corner at 0.34 m/s: 1.232 s at
    v1594, 1.246 s at v1620; a line's accepted start speed 0.26 m/s at v751, 0.37 m/s at
    v764, where a rung passed its check by 3e-4 and the faster ones failed by < 1 %). Each
    other rung of each section is tried in turn (the others as they are); every section
    of a trial that fails its check by c < 1.5 is replaced by itself stretched by 1.005·c
    (once); the trial is kept if the whole law is faster and every section passes its check
    (the sound last rung needs none). Where the fastest trial of a section still fails, the
    feasibility edge between it and the accepted limits is bisected (a blend λ of the two):
    it moves continuously with the speed data where a rung would jump.
    """
    m = len(ladders)
    sound = [ladders[k][-1][1] for k in range(m)]

    def plan(limits):
        b = boundary_speeds(limits, lengths, v_start)
        secs = [section_profile(limits[k], b[k], b[k + 1], lengths[k], k, label) for k in range(m)]
        return b, secs, sum(float(x.duration) for x in secs)

    def stretch(limits, b, secs, k) -> float:
        if limits[k] == sound[k]:
            return 0.0
        key = (limits[k], float(b[k]), float(b[k + 1]))
        if key not in checked:
            checked[key] = profile_stretch(
                secs[k], bounds[k], derivs, samples[k], limits[k], lim, memo
            )
        return checked[key]

    def attempt(limits, t_best):
        """(passes, limits, b, sections, time) of a trial, its failing sections stretched."""
        b, secs, t = plan(limits)
        if not t < t_best * (1.0 - 1e-9):
            return False, limits, b, secs, t
        cs = [stretch(limits, b, secs, i) for i in range(m)]
        if all(c <= 1.0 for c in cs):
            return True, limits, b, secs, t
        if any(c >= 1.5 for c in cs):
            return False, limits, b, secs, t
        limits = [
            x
            if c <= 1.0
            else tuple(y / (1.005 * c) ** p for y, p in zip(x, (1, 2, 2, 3), strict=True))
            for x, c in zip(limits, cs, strict=True)
        ]
        b, secs, t = plan(limits)
        ok = t < t_best * (1.0 - 1e-9) and all(stretch(limits, b, secs, i) <= 1.0 for i in range(m))
        return ok, limits, b, secs, t

    limits = [ladders[k][rung[k]][1] for k in range(m)]
    b, secs, best_t = plan(limits)
    for k in range(m):
        failed = None  # (time, limits of section k) of the fastest trial that failed
        for r in range(len(ladders[k])):
            trial = list(limits)
            trial[k] = ladders[k][r][1]
            if trial[k] == limits[k]:
                continue
            ok, t_limits, t_b, t_secs, t = attempt(trial, best_t)
            if ok:
                limits, b, secs, best_t = t_limits, t_b, t_secs, t
            elif t < best_t and (failed is None or t < failed[0]):
                failed = (t, trial[k])
        if failed is None:
            continue
        lo, hi = 0.0, 1.0
        here, there = np.array(limits[k]), np.array(failed[1])
        best = None
        for _ in range(_EDGE_BISECTIONS):
            lam = 0.5 * (lo + hi)
            trial = list(limits)
            trial[k] = tuple(float(x) for x in here + lam * (there - here))
            ok, t_limits, t_b, t_secs, t = attempt(trial, best_t)
            if ok:
                lo = lam
                best = (t_limits, t_b, t_secs, t)
            else:
                hi = lam
        if best is not None:
            limits, b, secs, best_t = best
    return secs, b


def _section_bounds(path: LinearPath, s_start: float) -> np.ndarray:
    """Where the time law's sections start and end on the path [m]: lines and corners; a line
    also gets a short end section next to each corner, where the spline's third derivative
    carries the corner's onset."""
    bounds = [s_start]
    for a, b in path.corner_spans():
        delta = min(END_SECTION_SHARE * (a - bounds[-1]), CORNER_APPROACH_M)
        bounds += [a - delta, a, b]
    bounds.append(path.length)
    for _, b in path.corner_spans():
        i = bounds.index(b)
        delta = min(END_SECTION_SHARE * (bounds[i + 1] - b), CORNER_APPROACH_M)
        bounds.insert(i + 1, b + delta)
    # Two corners that touch (each zone cut to half of a short line between them) leave
    # sections of zero length, which have no limits to propose: drop them.
    tol = 1e-12 * max(path.length, 1.0)
    kept = [bounds[0]]
    for x in bounds[1:-1]:
        if x > kept[-1] + tol:
            kept.append(x)
    if bounds[-1] - kept[-1] <= tol and len(kept) > 1:
        kept.pop()
    kept.append(bounds[-1])
    return np.array(kept)


def _insert_stretched_rung(ladder: list, rung: int, stretch: float) -> None:
    """The failed rung stretched in time by what it lacked (exact from rest to rest, close to
    it between moving boundaries) joins the untried rungs of ``ladder`` in the order of its
    rest-to-rest time; not if it is slower than the last (sound) rung."""
    c = 1.005 * stretch
    t, (v, a_up, a_down, j) = ladder[rung]
    entry = (t * c, (v / c, a_up / c**2, a_down / c**2, j / c**3))
    pos = rung + 1
    while pos < len(ladder) - 1 and ladder[pos][0] <= entry[0]:
        pos += 1
    if entry[0] < ladder[-1][0]:
        ladder.insert(pos, entry)
