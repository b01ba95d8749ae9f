"""Closed forms of jerk-limited (S-curve) speed changes: times, distances, reachable speeds."""

from __future__ import annotations

import math

import numpy as np


def rest_to_rest_time(d, v, a, j):
    """Duration of a rest-to-rest S-curve over distance d under (v, a, j) [s] (arrays)."""
    v = np.asarray(v, float)
    d_acc = 0.5 * v * _speed_change_time(v, a, j)
    reach = 2.0 * d_acc <= d
    lo, hi = np.zeros_like(v), v.copy()
    for _ in range(50):  # peak speed of a move too short to reach v
        mid = 0.5 * (lo + hi)
        fits = mid * _speed_change_time(mid, a, j) <= d
        lo = np.where(fits, mid, lo)
        hi = np.where(fits, hi, mid)
    with np.errstate(divide="ignore", invalid="ignore"):
        cruise = 2.0 * _speed_change_time(v, a, j) + (d - 2.0 * d_acc) / v
    return np.where(reach, cruise, 2.0 * _speed_change_time(lo, a, j))


def _speed_change_time(dv, a, j):
    """Duration of a jerk-limited speed change by dv from and to zero acceleration [s]."""
    dv = np.abs(dv)
    return np.where(dv <= a * a / j, 2.0 * np.sqrt(dv / j), dv / a + a / j)


def _speed_change_distance(v0: float, v1: float, a: float, j: float) -> float:
    """Distance of a jerk-limited speed change v0 -> v1 from and to zero acceleration [m].

    The S-curve is point-symmetric, so its mean speed is (v0 + v1)/2. Scalars only, in plain
    floats: :func:`reachable_speed` calls it ~60 times per boundary, where numpy's per-call
    overhead was 20x the arithmetic (the same operations in the same order as
    :func:`_speed_change_time`, so the same doubles).
    """
    dv = abs(v1 - v0)
    t = 2.0 * math.sqrt(dv / j) if dv <= a * a / j else dv / a + a / j
    return 0.5 * (v0 + v1) * t


def reachable_speed(v0: float, d: float, v_cap: float, a: float, j: float) -> float:
    """Largest speed in [v0, v_cap] reachable from v0 within distance d (v_cap >= v0).

    The largest double v with :func:`_speed_change_distance` (v0, v, a, j) <= d, which is
    what bisection converges to: from the closed form of D(v) = d (a cubic in sqrt(v - v0)
    while the speed change is too small to reach a, a quadratic in v - v0 beyond), polished
    by Newton steps, then moved by single doubles onto the edge. Bisection (80 steps) where
    that walk does not settle.
    """
    v0, d, v_cap, a, j = float(v0), float(d), float(v_cap), float(a), float(j)
    if _speed_change_distance(v0, v_cap, a, j) <= d:
        return v_cap
    v = v0 + _speed_change_for_distance(v0, d, a, j)
    v = min(max(v, v0), v_cap)
    for _ in range(64):
        if _speed_change_distance(v0, v, a, j) > d:
            if v <= v0:
                return v0
            v = math.nextafter(v, -math.inf)
            continue
        up = math.nextafter(v, math.inf)
        if up >= v_cap or _speed_change_distance(v0, up, a, j) > d:
            return v
        v = up
    return _bisected_speed(v0, d, v_cap, a, j)


def _speed_change_for_distance(v0: float, d: float, a: float, j: float) -> float:
    """dv >= 0 with D(v0, v0 + dv) = d [m/s] (D = :func:`_speed_change_distance`), closed form.

    Up to dv = a²/j (the acceleration never reaches a): D = (2·v0 + x²)·x/√j with x = √dv, a
    depressed cubic x³ + 2·v0·x − d·√j = 0 with one real root (Cardano), polished by two
    Newton steps. Beyond: D = (2·v0 + dv)·(dv/a + a/j)/2, a quadratic in dv (its positive root,
    in the cancellation-free form).
    """
    dv_a = a * a / j
    if d <= (2.0 * v0 + dv_a) * a / j:
        p, q = 2.0 * v0, -d * math.sqrt(j)
        w = -0.5 * q + math.sqrt(0.25 * q * q + p * p * p / 27.0)
        x = w ** (1.0 / 3.0)
        x = x - p / (3.0 * x) if x > 0.0 else 0.0
        for _ in range(2):
            f_prime = 3.0 * x * x + p
            if f_prime > 0.0:
                x -= (x * x * x + p * x + q) / f_prime
        return max(x, 0.0) ** 2
    b = dv_a + 2.0 * v0
    c = 2.0 * v0 * dv_a - 2.0 * a * d
    return -2.0 * c / (b + math.sqrt(b * b - 4.0 * c))


def _bisected_speed(v0: float, d: float, v_cap: float, a: float, j: float) -> float:
    """:func:`reachable_speed` by bisection, stopped at its fixed point."""
    lo, hi = v0, v_cap
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if _speed_change_distance(v0, mid, a, j) <= d:
            if mid == lo:
                break
            lo = mid
        else:
            if mid == hi:
                break
            hi = mid
    return lo
