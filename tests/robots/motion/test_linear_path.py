"""The TCP path's speed limit (robots/motion/linear_path.py)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robots.errors import MotionError
from robots.motion.linear_path import LinearPath


def _septic_slopes(u):
    """dh0/du and dh1/du of the corner's septic Hermite basis, as the per-sample formula."""
    dh0 = -140 * u**3 + 420 * u**4 - 420 * u**5 + 140 * u**6
    dh1 = 1 - 80 * u**3 + 225 * u**4 - 216 * u**5 + 70 * u**6
    return dh0, dh1


def per_sample_speed_limit(path: LinearPath, s: np.ndarray) -> np.ndarray:
    """The speed limit as it was computed before the per-corner constants: every corner's
    span scanned for every sample, every constant derived per sample."""
    s = np.asarray(s, float)
    kind = np.zeros(len(s), int)
    idx = np.clip(np.searchsorted(path.s_points, s, side="right") - 1, 0, len(path.ell) - 1)
    for k, (a, b) in enumerate(path.corner_spans()):
        m = (s > a) & (s < b)
        kind[m], idx[m] = 1, k
    with np.errstate(divide="ignore"):
        line_lim = np.minimum(
            path.v_tcp * path.ell / path.lengths, path.v_ori * path.ell / path.angles
        )
    out = line_lim[idx].astype(float)
    corner = kind == 1
    k = idx[corner]
    s_entry = path.s_points[k + 1] - path.e_in[k]
    sigma = path.e_in[k] + path.e_out[k]
    u, alpha, beta = (s[corner] - s_entry) / sigma, sigma / path.e_in[k], sigma / path.e_out[k]
    dh0, dh1 = _septic_slopes(u)
    dh0_w, dh1_w = _septic_slopes(1 - u)
    da, db = (dh0 - alpha * dh1) / sigma, (-dh0_w + beta * dh1_w) / sigma
    rr = path.radii[k]
    pb = path.points[k + 1]
    u1 = (pb - path.points[k]) / path.lengths[k][:, None]
    u2 = (path.points[k + 2] - pb) / path.lengths[k + 1][:, None]
    dp = np.linalg.norm(-da[:, None] * rr[:, None] * u1 + db[:, None] * rr[:, None] * u2, axis=1)
    dth = (
        np.abs(da) * rr * path.angles[k] / path.lengths[k]
        + np.abs(db) * rr * path.angles[k + 1] / path.lengths[k + 1]
    )
    w = 1 - np.clip(u, 0.0, 1.0)
    wgt = 1 - 35 * w**4 + 84 * w**5 - 70 * w**6 + 20 * w**7
    vt = path.v_tcp[k] + (path.v_tcp[k + 1] - path.v_tcp[k]) * wgt
    vo = path.v_ori[k] + (path.v_ori[k + 1] - path.v_ori[k]) * wgt
    with np.errstate(divide="ignore"):
        out[corner] = np.minimum(vt / dp, np.where(dth > 0, vo / dth, np.inf))
    return out


def zigzag_path(rng, radii, n_lines: int = 5) -> LinearPath:
    """Random lines (0.2-1 m, turning by up to 0.6 rad each) with the given corner radii."""
    points = np.cumsum(rng.uniform(-0.6, 0.6, size=(n_lines + 1, 3)), axis=0)
    rotations = [np.eye(3)]
    for _ in range(n_lines):
        rotations.append(rotations[-1] @ pin.exp3(rng.uniform(-0.35, 0.35, 3)))
    return LinearPath(
        points,
        np.array(rotations),
        np.asarray(radii, float),
        rng.uniform(0.2, 2.0, n_lines),
        rng.uniform(0.5, 3.0, n_lines),
    )


def test_speed_limit_is_the_per_sample_formula_bit_for_bit(rng):
    # Per-corner constants, one search for the corner and shared powers reorganise the work,
    # not the arithmetic: on random samples, every knot, the lines' ends and the corners'
    # entries and exits (where a sample is on a line, not in the corner), the same doubles.
    # Corners of zone radii from 1 cm to half the shorter line; corners 1 and 2 at half of
    # line 2, the shortest of lines 1-3, so that they touch (the exit of one and the entry of
    # the next one the same point in two roundings).
    done = 0
    while done < 4:
        path = zigzag_path(rng, np.full(4, 0.01))
        ln = path.lengths
        if not (ln[2] <= ln[1] and ln[2] <= ln[3]):
            continue
        half = 0.5 * np.minimum(ln[:-1], ln[1:])
        radii = np.minimum(rng.uniform(0.01, 0.4, 4), half)
        radii[1] = radii[2] = 0.5 * ln[2]
        path = LinearPath(path.points, path.rotations, radii, path.v_tcp, path.v_ori)
        assert abs(path.corner_spans()[1][1] - path.corner_spans()[2][0]) < 1e-12
        done += 1
        edges = np.array([x for span in path.corner_spans() for x in span])
        s = np.concatenate(
            [rng.uniform(0.0, path.length, 20_000), path.knots(), path.s_points, edges]
        )
        got = path.speed_limit(s)
        assert np.array_equal(got, per_sample_speed_limit(path, s))
        assert np.all(got > 0.0)


def test_lines_without_corners_keep_their_own_limit(rng):
    # With no corner every sample is on a line: min(v_tcp/(length/ℓ), v_ori/(angle/ℓ)).
    path = zigzag_path(rng, np.zeros(0), n_lines=1)
    s = rng.uniform(0.0, path.length, 100)
    expected = min(
        path.v_tcp[0] * path.ell[0] / path.lengths[0], path.v_ori[0] * path.ell[0] / path.angles[0]
    )
    assert np.all(path.speed_limit(s) == expected)


def test_corner_zones_out_of_order_are_refused(rng):
    # A radius beyond its line puts a corner's entry before the previous corner's: the corner
    # of a sample would depend on how the spans are searched. The planner cuts radii to half
    # of both lines, so a path that has one is a caller's error.
    path = zigzag_path(rng, np.full(4, 0.01))
    radii = np.full(4, 0.01)
    radii[1] = 1.5 * path.lengths[1]
    with pytest.raises(MotionError, match="out of order"):
        LinearPath(path.points, path.rotations, radii, path.v_tcp, path.v_ori)
