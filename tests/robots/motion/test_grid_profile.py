"""The quintic realisation of a grid law (robots/motion/grid_profile.py): its samples against
each interval's polynomial evaluated independently, and its time stretch."""

from __future__ import annotations

import numpy as np

from robots.motion.grid_profile import GridProfile, quintic_coefficients


def random_profile(rng, n=60) -> GridProfile:
    """Rising s through random positive speeds and accelerations of either sign."""
    h = rng.uniform(1e-3, 2e-2, n)
    sd = np.concatenate([[0.0], rng.uniform(0.1, 2.0, n - 1), [0.0]])
    s = np.concatenate([[0.0], np.cumsum(h * 0.5 * (sd[:-1] + sd[1:]))])
    sdd = rng.normal(0.0, 5.0, n + 1)
    return GridProfile(s, np.concatenate([[0.0], np.cumsum(h)]), sd, sdd)


def test_samples_are_each_intervals_quintic_and_its_derivatives(rng):
    # s, ṡ, s̈, s⃛, s⁗ at random times against numpy's polynomial of the same interval and its
    # derivatives (another evaluation order: 1e-12 relative to the size of the terms, ~100
    # roundings of ~1e-16), before and after a first evaluation built the cached columns
    prof = random_profile(rng)
    t = np.sort(rng.uniform(0.0, prof.duration_s, 500))
    first = prof.evaluate(t, snap=True)
    again = prof.evaluate(t, snap=True)
    for a, b in zip(first, again, strict=True):
        assert np.array_equal(a, b)  # the cached columns give the same doubles
    s, sd, sdd = prof.s_nodes, prof.sd_nodes, prof.sdd_nodes
    h = np.diff(prof.t_nodes)
    coeffs = quintic_coefficients(s[:-1], sd[:-1], sdd[:-1], s[1:], sd[1:], sdd[1:], h)
    i = np.clip(np.searchsorted(prof.t_nodes, t, side="right") - 1, 0, len(h) - 1)
    tau = t - prof.t_nodes[i]
    for order, got in enumerate(first):
        want = np.array(
            [
                np.polynomial.Polynomial(coeffs[k]).deriv(order)(x)
                for k, x in zip(i, tau, strict=True)
            ]
        )
        scale = np.max(np.abs(coeffs)) * max(1.0, np.max(h)) ** 5 * 120.0
        if order == 0:
            want = np.clip(want, 0.0, prof.length)
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12 * scale)


def test_stretched_profile_runs_the_same_path_slower(rng):
    # s_c(t) = s(t/c): the same s at c·t, ṡ/c, s̈/c², s⃛/c³, s⁗/c⁴ (1e-12 relative: the
    # stretched quintics are built from scaled nodes, so they differ in their roundings)
    prof = random_profile(rng)
    c = 1.37
    slow = prof.stretched(c)
    t = np.sort(rng.uniform(0.0, prof.duration_s, 300))
    fast_vals = prof.evaluate(t, snap=True)
    slow_vals = slow.evaluate(c * t, snap=True)
    for k, (a, b) in enumerate(zip(fast_vals, slow_vals, strict=True)):
        np.testing.assert_allclose(b * c**k, a, rtol=1e-12, atol=1e-12 * np.max(np.abs(a)))
    assert slow.duration_s == prof.duration_s * c
