"""Section profiles: 1-DoF ruckig S-curves between boundary speeds, checked and stretched."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import ruckig

from robots.errors import MotionError
from robots.memo import Memo
from robots.motion.move_limits import MoveLimits
from robots.motion.scurve import reachable_speed
from robots.motion.settings import TORQUE_CHECK_SHARE


def boundary_speeds(limits, lengths: np.ndarray, v_start: float) -> np.ndarray:
    """Path speeds at the section boundaries (zero path acceleration there)."""
    m = len(limits)
    b = np.zeros(m + 1)
    b[0] = min(v_start, limits[0][0])
    for k in range(1, m):
        b[k] = min(limits[k - 1][0], limits[k][0])
    for k in range(m - 1, -1, -1):  # backward: section k must slow from b[k] to b[k+1]
        _, _, a_down, j = limits[k]
        if b[k] > b[k + 1]:
            b[k] = reachable_speed(b[k + 1], lengths[k], b[k], a_down, j)
    for k in range(m):  # forward: section k must speed up from b[k] to b[k+1]
        _, a_up, _, j = limits[k]
        if b[k + 1] > b[k]:
            b[k + 1] = reachable_speed(b[k], lengths[k], b[k + 1], a_up, j)
    return b


def section_profile(
    limits, b0: float, b1: float, length: float, k: int, label: str
) -> ruckig.Trajectory:
    """Time-optimal 1-DoF ruckig profile of section k under (V, A_up, A_down, J)."""
    v, a_up, a_down, j = limits
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.current_velocity = [0.0], [float(b0)]
    inp.current_acceleration = [0.0]
    inp.target_position, inp.target_velocity = [float(length)], [float(b1)]
    inp.target_acceleration = [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a_up], [j]
    inp.min_acceleration = [-a_down]
    inp.min_velocity = [0.0]
    traj = ruckig.Trajectory(1)
    try:
        res = ruckig.Ruckig(1).calculate(inp, traj)
    except RuntimeError as e:
        raise MotionError(f"{label}: ruckig failed on path section {k}: {e}") from e
    if res not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise MotionError(f"{label}: no jerk-limited time law for path section {k} ({res})")
    return traj


def fourth_derivative(spline):
    """d⁴q/ds⁴ of the joint spline (zero for splines of degree < 4)."""
    if spline.k >= 4:
        return spline.derivative(4)
    return lambda s: np.zeros((len(np.atleast_1d(s)), spline.c.shape[-1]))


def path_key(derivs, lim: MoveLimits) -> bytes:
    """A digest of everything a section check depends on besides the section's own profile:
    the joint path's derivative spline (q′, whose derivatives are q″ and q‴) and the limits,
    torque bound included. Equal digests: equal checks (:func:`profile_stretch`)."""
    h = hashlib.blake2b(digest_size=16)
    d1 = derivs[0]
    arrays = [d1.t, d1.c, np.array([float(d1.k)])]
    arrays += [lim.max_velocity_rad_s, lim.max_acceleration_rad_s2, lim.max_jerk_rad_s3]
    if lim.torque is not None:
        t = lim.torque
        arrays += [t.s, t.a, t.b, t.lower, t.upper]
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
        h.update(repr(np.shape(a)).encode())
    return h.digest()


#: :func:`profile_stretch` results, by the path (:func:`path_key`), the section's start, its
#: limits, the maxima of its derivatives and its ruckig profile (every phase's duration, jerk
#: and start state). The planner checks the same section profile again and again: the rungs
#: of a section's ladder from rest to rest at every setting of a sweep where the section's
#: limits do not change (a v_tcp sweep leaves a corner's joint-limited rungs as they are), and
#: the whole cycle an operation comes from. Entries are ~300 bytes.
_STRETCHES = Memo(100_000)
#: Samples per chunk of :func:`profile_stretch`'s check (memory only: the result does not
#: depend on it; 2e5 samples × 6 joints × a few arrays stay within some 100 MB).
CHECK_CHUNK = 200_000
#: Smallest sample spacing of :func:`profile_stretch`'s check [s] (choice: 10 µs, 25× finer
#: than the grid law's check step CHECK_STEP_S; normal sections use 0.1-2 ms).
MIN_CHECK_DT_S = 1e-5


def profile_stretch(
    traj: ruckig.Trajectory,
    s0: float,
    derivs,
    maxima,
    limits,
    lim: MoveLimits,
    key: bytes | None = None,
) -> float:
    """How much section profile s(t) must be stretched in time to keep every joint limit
    and, for a path with a torque bound (``lim.torque``), the torque bound.

    Returns c = max(r_v, √r_a, ∛r_j) over the joints, r the ratio of a checked bound to its
    limit: c ≤ 1 means the profile keeps every joint's velocity, acceleration and jerk
    limit; otherwise s(t/c) would (inf if the profile cannot be checked).

    Exact values at samples of every ruckig phase (both ends included, with that phase's
    jerk): q̇ = q′ṡ, q̈ = q′s̈ + q″ṡ², q⃛ = q′s⃛ + 3q″ṡs̈ + q‴ṡ³. Between samples dt apart
    a quantity moves by at most (its derivative's bound)·dt/2, so each sample must stay
    below its limit by that much: a_max·dt/2 for q̇, j_max·dt/2 for q̈, and for q⃛ the
    bound of its derivative inside a phase (s⃛ constant),
    |4q″ṡs⃛ + 3q″s̈² + 6q‴ṡ²s̈ + q⁗ṡ⁴| ≤ 4|q″|VJ + 3|q″|A² + 6|q‴|V²A + |q⁗|V⁴
    (section maxima of |q″|, |q‴|, |q⁗| with +2 %). dt is chosen so that these slacks are at
    most 0.4 % of the limits. This chain is sound: jerk everywhere ≤ r_j·j_max, hence the
    acceleration between samples (≤ r_a·a_max), hence the velocity (≤ r_v·v_max); the
    profile stretched by c has q̇/c, q̈/c², q⃛/c³, all within the limits.

    ``key``: the path's :func:`path_key`; given it, a check made before in this process is
    not made again.
    """
    prof = traj.profiles[0][0]
    if prof.brake.duration > 0.0 or prof.accel.duration > 0.0:
        return math.inf
    if key is not None:
        memo_key = (
            key,
            float(s0),
            tuple(limits),
            np.concatenate([np.ravel(m) for m in maxima]).tobytes(),
            *(tuple(x) for x in (prof.t, prof.j, prof.p, prof.v, prof.a)),
        )
        return _STRETCHES.get(
            memo_key, lambda: profile_stretch(traj, s0, derivs, maxima, limits, lim)
        )
    v, a_up, a_down, j = limits
    a_top = max(a_up, a_down)
    m2, m3, m4 = maxima
    snap = 4.0 * m2 * v * j + 3.0 * m2 * a_top**2 + 6.0 * m3 * v * v * a_top + m4 * v**4
    with np.errstate(divide="ignore"):
        dt = float(
            min(
                np.min(0.008 * lim.max_acceleration_rad_s2 / lim.max_jerk_rad_s3),
                np.min(0.008 * lim.max_velocity_rad_s / lim.max_acceleration_rad_s2),
                np.min(np.where(snap > 0, 0.008 * lim.max_jerk_rad_s3 / snap, np.inf)),
                2e-3,
            )
        )
    # A floor on dt keeps a tight corner's check (snap bounds of 1e6 and more) from taking
    # hours: the slack 0.5·dt·bound below holds for any dt, so a coarser dt only makes the
    # check more conservative (the section slower), never lets a limit through.
    dt = max(dt, MIN_CHECK_DT_S)
    taus, phase = [], []
    for i, dur in enumerate(prof.t):
        if dur > 0.0:
            n = int(math.ceil(dur / dt)) + 1
            taus.append(np.linspace(0.0, dur, n))
            phase.append(np.full(n, i))
    if not taus:
        return 0.0
    tau = np.concatenate(taus)
    ph = np.concatenate(phase)
    # Per-joint maxima over the samples, in chunks: a section with a tight corner has a large
    # snap bound and so a fine dt (millions of samples); every ratio below is a monotone
    # function of these maxima, so the chunked result is the same to the last bit.
    n_j = len(lim.max_jerk_rad_s3)
    m_qd, m_qdd, m_qddd = np.zeros(n_j), np.zeros(n_j), np.zeros(n_j)
    r_t = 0.0
    for lo in range(0, len(tau), CHECK_CHUNK):
        t_c, p_c = tau[lo : lo + CHECK_CHUNK], ph[lo : lo + CHECK_CHUNK]
        p0, v0, a0, jj = (np.asarray(x, float)[p_c] for x in (prof.p, prof.v, prof.a, prof.j))
        s = s0 + p0 + v0 * t_c + 0.5 * a0 * t_c**2 + jj * t_c**3 / 6.0
        sd = v0 + a0 * t_c + 0.5 * jj * t_c**2
        sdd = a0 + jj * t_c
        d1, d2, d3 = (d(s) for d in derivs)
        m_qd = np.maximum(m_qd, np.max(np.abs(d1 * sd[:, None]), axis=0))
        m_qdd = np.maximum(
            m_qdd, np.max(np.abs(d1 * sdd[:, None] + d2 * (sd * sd)[:, None]), axis=0)
        )
        qddd = d1 * jj[:, None] + 3.0 * d2 * (sd * sdd)[:, None] + d3 * (sd**3)[:, None]
        m_qddd = np.maximum(m_qddd, np.max(np.abs(qddd), axis=0))
        # the torque bound (a linear path's): its dynamic part a·s̈ + b·ṡ² scales by 1/c²
        if lim.torque is not None:
            r_t = max(r_t, lim.torque.ratio(s, sd, sdd) / TORQUE_CHECK_SHARE)
    # Bounds on the whole profile, in the order of the chain (a profile that fails moves
    # faster than its limits between samples too: each slack uses the bound found before).
    r_j = float(np.max((m_qddd + 0.5 * dt * snap) / lim.max_jerk_rad_s3))
    r_a = float(
        np.max(
            (m_qdd + 0.5 * dt * max(r_j, 1.0) * lim.max_jerk_rad_s3) / lim.max_acceleration_rad_s2
        )
    )
    r_v = float(
        np.max(
            (m_qd + 0.5 * dt * max(r_a, 1.0) * lim.max_acceleration_rad_s2) / lim.max_velocity_rad_s
        )
    )
    return max(r_v, math.sqrt(r_a), float(np.cbrt(r_j)), math.sqrt(r_t)) * (1.0 + 1e-6)
