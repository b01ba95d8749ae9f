"""Moments of a running operation's remaining time, given how long it has run (thesis [62]).

The online controller (Paper D, thesis §5.2) sees an operation that started at S_i and has not
finished at t_k. Its duration D_i = d_i + E_i is modelled as normal, N(μ, σ²) with
μ = d_i + E[E_i] and σ² = Var[E_i] (the normal approximation of Paper B, whatever the true
distribution of E_i), and conditioned on D_i > τ = t_k − S_i: a normal truncated below at τ.
With α = (τ − μ)/σ and the inverse Mills ratio λ = φ(α)/(1 − Φ(α)),

    E[D − τ | D > τ]   = σ(λ − α),
    Var[D − τ | D > τ] = σ²(1 + αλ − λ²)           (Johnson, Kotz & Balakrishnan, ch. 13).

λ is computed as sqrt(2/π)/erfcx(α/√2), which stays exact where 1 − Φ(α) underflows. Beyond
α = ASYMPTOTIC_SWITCH the differences λ − α and 1 + αλ − λ² cancel digits, so the asymptotic
series of the Mills ratio is used instead (see :func:`_tail_series`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy import special

from stations.errors import StationsError

#: α above which the remaining-time moments come from the Mills-ratio series. The closed
#: form's 1 + αλ − λ² (size 1/α²) subtracts terms of size α², so it keeps a relative accuracy
#: of about α⁴·1e-16 (1e-10 at α = 30); the truncated series is off by 3e-7 at α = 20 and by
#: (20/α)⁸ of that beyond (measured against the closed form), ~1e-8 at α = 30.
ASYMPTOTIC_SWITCH = 30.0


@dataclass(frozen=True)
class RemainingMoments:
    """Mean [s] and variance [s²] of the remaining time D − τ of a running operation."""

    mean_s: float
    variance_s2: float


def _tail_series(alpha: float) -> tuple[float, float]:
    """(λ − α, 1 + αλ − λ²) for large α from the Mills ratio series.

    (1 − Φ(α))/φ(α) = S/α with S = 1 − u + 3u² − 15u³ + 105u⁴ − 945u⁵ …, u = 1/α², so
    λ = α/S, λ − α = α(1 − S)/S and 1 + αλ − λ² = (S² − (1 − S)/u)/S², whose leading 1
    cancels in closed form: S² − (1 − S)/u = u − 8u² + 69u³ − 696u⁴ + O(u⁵).
    """
    u = 1.0 / (alpha * alpha)
    one_minus_s = u * (1.0 - 3.0 * u + 15.0 * u**2 - 105.0 * u**3 + 945.0 * u**4)
    s = 1.0 - one_minus_s
    excess = alpha * one_minus_s / s
    var_factor = u * (1.0 - 8.0 * u + 69.0 * u**2 - 696.0 * u**3) / (s * s)
    return excess, var_factor


def remaining_moments(mean_s: float, variance_s2: float, elapsed_s: float) -> RemainingMoments:
    """Moments of D − τ given D > τ, for D ~ N(mean_s, variance_s2) and τ = elapsed_s.

    Args:
        mean_s: μ = d_i + E[E_i] [s].
        variance_s2: σ² = Var[E_i] [s²], ≥ 0; 0 gives the deterministic remainder
            max(μ − τ, 0) with variance 0.
        elapsed_s: τ = t_k − S_i ≥ 0 [s], how long the operation has run.

    Returns:
        The mean and variance of the remaining time (thesis μ_{i_k|t_k} − τ and v_{i_k|t_k}).
    """
    for name, value in (("mean_s", mean_s), ("variance_s2", variance_s2), ("elapsed_s", elapsed_s)):
        if not math.isfinite(value):
            raise StationsError(f"remaining_moments: {name} = {value!r} is not finite")
    if variance_s2 < 0 or elapsed_s < 0:
        raise StationsError(
            f"remaining_moments: variance_s2 = {variance_s2}, elapsed_s = {elapsed_s} "
            "(need both >= 0)"
        )
    if variance_s2 == 0.0:
        return RemainingMoments(max(mean_s - elapsed_s, 0.0), 0.0)
    sigma = math.sqrt(variance_s2)
    alpha = (elapsed_s - mean_s) / sigma
    if alpha > ASYMPTOTIC_SWITCH:
        excess, var_factor = _tail_series(alpha)
    else:
        lam = math.sqrt(2.0 / math.pi) / float(special.erfcx(alpha / math.sqrt(2.0)))
        excess = lam - alpha
        var_factor = 1.0 + alpha * lam - lam * lam
    # var_factor is in (0, 1) mathematically; max() only removes rounding at its ends
    return RemainingMoments(sigma * excess, variance_s2 * min(max(var_factor, 0.0), 1.0))
