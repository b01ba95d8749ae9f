"""Remaining-time moments of a running operation against Monte Carlo of truncated draws."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stations.errors import StationsError
from stations.online.conditional import ASYMPTOTIC_SWITCH, _tail_series, remaining_moments


@pytest.mark.parametrize(
    ("mean_s", "std_s", "elapsed_s"),
    [
        (1.4, 0.087, 0.0),  # just started: the untruncated normal (α = −16)
        (1.4, 0.087, 1.3),  # a weld past most of its spread's lower half
        (1.4, 0.087, 1.5),  # beyond its mean: α = 1.15
        (1.0, 0.05, 1.12),  # a move 2.4 σ late
        (2.0, 0.5, 3.0),  # far in the tail, α = 2
    ],
)
def test_moments_match_truncated_monte_carlo(rng, mean_s, std_s, elapsed_s):
    n = 400_000
    draws = rng.normal(mean_s, std_s, size=4 * n)
    kept = draws[draws > elapsed_s][:n] - elapsed_s
    assert kept.size > 10_000  # enough survivors for the bounds below
    got = remaining_moments(mean_s, std_s**2, elapsed_s)
    # Sample mean within 5 standard errors (a false alarm once in 1.7 million runs).
    se_mean = kept.std() / math.sqrt(kept.size)
    assert abs(got.mean_s - kept.mean()) < 5 * se_mean
    # Sample variance: its SE is sqrt((m4 − σ⁴)/n), from the fourth central moment.
    m4 = np.mean((kept - kept.mean()) ** 4)
    se_var = math.sqrt((m4 - kept.var() ** 2) / kept.size)
    assert abs(got.variance_s2 - kept.var()) < 5 * se_var


def test_asymptotic_series_meets_closed_form_at_the_switch():
    # Two independent computations of (λ − α, 1 + αλ − λ²) at the switch point: the closed
    # form via erfcx and the Mills-ratio series. Their measured gap there is 1.3e-8 relative
    # (the closed form's rounding, α⁴·1e-16 ≈ 1e-10, and the series' truncation); 1e-7
    # still catches a wrong term: dropping the smallest one kept (696u³) shifts the variance
    # factor by 696/30⁶ ≈ 1e-6 relative, a wrong u² coefficient by ≥ 1/30⁴ ≈ 1.2e-6.
    from scipy import special

    a = ASYMPTOTIC_SWITCH
    lam = math.sqrt(2 / math.pi) / special.erfcx(a / math.sqrt(2))
    excess, var_factor = _tail_series(a)
    assert excess == pytest.approx(lam - a, rel=1e-7)
    assert var_factor == pytest.approx(1 + a * lam - lam * lam, rel=1e-7)


def test_far_tail_is_exponential_like():
    # For α → ∞ the excess over τ is exponential with rate α/σ: mean σ/α, variance σ²/α²
    # (to first order in 1/α²; at α = 1000 the next terms are ~1e-6 relative).
    sigma, alpha = 0.1, 1000.0
    got = remaining_moments(0.0, sigma**2, alpha * sigma)
    assert got.mean_s == pytest.approx(sigma / alpha, rel=1e-5)
    assert got.variance_s2 == pytest.approx((sigma / alpha) ** 2, rel=1e-5)


def test_zero_variance_is_the_deterministic_remainder():
    got = remaining_moments(1.5, 0.0, 0.4)
    assert got.mean_s == pytest.approx(1.1, abs=1e-15) and got.variance_s2 == 0.0
    # an overdue deterministic operation finishes now, not in negative time
    assert remaining_moments(1.5, 0.0, 2.0).mean_s == 0.0


def test_bad_input_names_the_field():
    with pytest.raises(StationsError, match="elapsed_s"):
        remaining_moments(1.0, 0.01, -0.1)
    with pytest.raises(StationsError, match="variance_s2"):
        remaining_moments(1.0, math.nan, 0.1)
