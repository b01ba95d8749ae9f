"""The dense check of a grid law's realisation: how much it must be stretched in time.

A law of :mod:`robots.motion.jerk_law` is realised in time by
:class:`robots.motion.grid_profile.GridProfile` (interval durations ∫ds/ṡ), and that
realisation, not the LP, is what is checked: on samples at most 0.25 ms apart every joint's
velocity, acceleration and jerk, the torque bound and the TCP limit (:func:`law_stretch`); a
realisation that lacks c > 1 is run c times slower, which holds exactly (q̇/c, q̈/c², q⃛/c³,
dynamic torque /c²).
"""

from __future__ import annotations

import math

import numpy as np

from robots.motion.grid_profile import GridProfile
from robots.motion.linear_path import LinearPath
from robots.motion.move_limits import MoveLimits
from robots.motion.path_derivatives import PathDerivatives
from robots.motion.settings import TORQUE_CHECK_SHARE

#: Longest sample spacing of the realisation's check [s].
CHECK_STEP_S = 2.5e-4
#: Samples the check evaluates at once [1] (choice: on the (joints, samples) layout, on the
#: 47 laws of scripts/bench_grid_law.py's capture, ~11 000 samples each, medians of 8
#: interleaved replays: 6.7 ms per law CPU, against 7.5 with 2048, 7.0 with 4096, 6.7 with
#: 16 384 and 7.3 in one block; its (joints, samples) temporaries are ~400 kB each).
CHECK_BLOCK = 8192


def law_stretch(prof: GridProfile, path: LinearPath, derivs, lim: MoveLimits) -> float:
    """How much the realised law must be stretched in time to keep every joint limit, the
    torque bound and the TCP/orientation limit (c ≤ 1: it keeps them; inf: s(t) runs
    backwards somewhere, not a law).

    Exact q̇ = q′ṡ, q̈ = q′s̈ + q″ṡ², q⃛ = q′s⃛ + 3q″ṡs̈ + q‴ṡ³ on samples at most
    CHECK_STEP_S apart and at every node, each sample below its limit by what the quantity
    can move before the next sample (:func:`_slack`: the derivative of the quantity at the
    sample and its neighbours — joint snap q⁗ = q′s⁗ + 4q″ṡs⃛ + 3q″s̈² + 6q‴ṡ²s̈ + q⁗ṡ⁴ for
    the jerk — × 1.5 × dt/2; the 1.5: between samples ≤ 0.25 ms apart the derivative of these
    paths changes by far less than half). The samples go CHECK_BLOCK at a time, each block
    with its two neighbours for the slack: every quantity is per sample, so the numbers are
    those of one block.

    Cost (the check was ~25 % of a grid law's CPU, ~15 % now): q′ … q⁗ come from
    :class:`robots.motion.path_derivatives.PathDerivatives` (one interval search and Horner's
    rule for all four), and the torque bound, the costliest term per sample, is evaluated
    exactly only at the samples where a cheap upper bound of it could exceed the other
    limits' stretch (:meth:`robots.model.dynamic_limits.PathTorque.ratio_above`, ~4 % of
    Station A's R4 samples): the stretch is the same double as with every sample evaluated.
    """
    t = _check_times(prof.t_nodes)
    sv, sd, sdd, sddd, sdddd = prof.evaluate(t, snap=True)
    if np.min(sd) < -1e-9 or np.any(np.diff(sv) < -1e-12):
        return math.inf
    spacing = _spacing(t)
    # the TCP limit: per sample, so all samples in one call
    r_p = float(np.max((sd + _slack(spacing, np.abs(sdd)[None])[0]) / path.speed_limit(sv)))
    q = PathDerivatives(derivs)
    r_v = r_a = r_j = -math.inf
    n = len(t)
    for lo in range(0, n, CHECK_BLOCK):
        hi = min(lo + CHECK_BLOCK, n)
        a, b = max(lo - 1, 0), min(hi + 1, n)  # the block and its neighbours, for _slack
        inner = slice(lo - a, hi - a)
        v, vv, vvv, v4 = sd[a:b], sdd[a:b], sddd[a:b], sdddd[a:b]
        # (joints, samples): each product of the chain rule scales every joint by one value
        # per sample, which NumPy does ~2x faster along the long axis than broadcast over 6
        # columns (the transposes cost less than that); every number is per element, so the
        # doubles are those of the (samples, joints) layout
        q1, q2, q3, q4 = (d.T.copy() for d in q.at(sv[a:b]))
        # the chain rule's sums term by term in place (blocks are below NumPy's size for
        # eliding temporaries): the doubles of the sums written out
        vsq = v * v
        qd = q1 * v
        qdd = q1 * vv
        qdd += q2 * vsq
        qddd = q1 * vvv
        qddd += q2 * (3.0 * v * vv)
        qddd += q3 * (vsq * v)
        q4t = q1 * v4
        q4t += q2 * (4.0 * v * vvv + 3.0 * vv * vv)
        q4t += q3 * (6.0 * vsq * vv)
        q4t += q4 * (vsq * vsq)
        # only magnitudes from here on: each taken once, in place
        for quantity in (qd, qdd, qddd, q4t):
            np.abs(quantity, out=quantity)
        gap = spacing[a:b]
        j = _slack(gap, q4t)
        j += qddd
        r_j = max(r_j, float(np.max(j[:, inner] / lim.max_jerk_rad_s3[:, None])))
        acc = _slack(gap, qddd)
        acc += qdd
        r_a = max(r_a, float(np.max(acc[:, inner] / lim.max_acceleration_rad_s2[:, None])))
        vel = _slack(gap, qdd)
        vel += qd
        r_v = max(r_v, float(np.max(vel[:, inner] / lim.max_velocity_rad_s[:, None])))
    others = max(r_v, math.sqrt(max(r_a, 0.0)), float(np.cbrt(r_j)), r_p)
    r_t = 0.0
    if lim.torque is not None:
        # the torque ratio matters where its root could exceed the other limits' stretch;
        # the floor is 1e-9 below their square, so that a ratio below it has a root below
        # them after rounding too
        floor = others * others * TORQUE_CHECK_SHARE * (1.0 - 1e-9)
        r_t = lim.torque.ratio_above(sv, sd, sdd, floor) / TORQUE_CHECK_SHARE
    return max(others, math.sqrt(r_t)) * (1 + 1e-6)


def _check_times(t_nodes: np.ndarray) -> np.ndarray:
    """The check's sample times: each node interval cut into m = max(⌈h/CHECK_STEP_S⌉, 4)
    equal steps, and the last node. The doubles of ``np.linspace(t_i, t_i+1, m + 1)[:-1]``
    per interval (k·(h/m) + t_i, k = 0 … m−1), in one pass over all intervals."""
    h = t_nodes[1:] - t_nodes[:-1]
    m = np.maximum(np.ceil(h / CHECK_STEP_S).astype(np.int64), 4)
    interval = np.repeat(np.arange(len(h)), m)
    k = (np.arange(int(m.sum())) - np.repeat(np.cumsum(m) - m, m)).astype(float)
    return np.concatenate([k * (h / m)[interval] + t_nodes[:-1][interval], t_nodes[-1:]])


def _spacing(t: np.ndarray) -> np.ndarray:
    """The longer of each sample's two spacings [s] (the first and last sample: their one)."""
    gaps = np.diff(t)
    return np.maximum(np.concatenate([gaps[:1], gaps]), np.concatenate([gaps, gaps[-1:]]))


def _slack(spacing: np.ndarray, magnitude: np.ndarray) -> np.ndarray:
    """What a quantity can move between a sample and its neighbours, given the magnitude
    |derivative| of its derivative at the samples (shape (dof, n): samples along the last
    axis) and the samples' :func:`_spacing`: the largest magnitude of the sample and its two
    neighbours × 1.5 × the longer of its two spacings / 2. Local, so that the short intervals
    next to a stop, where the snap is large but the samples are dense, do not set the slack
    of the whole law."""
    near = magnitude.copy()
    np.maximum(near[:, 1:], magnitude[:, :-1], out=near[:, 1:])
    np.maximum(near[:, :-1], magnitude[:, 1:], out=near[:, :-1])
    near *= 0.75 * spacing
    return near
