"""Peak-power signatures: the peak DC power p̂_i(d) of one operation against its duration.

Every sweep point records, beside its energy, the peak of the power its data set counts
(``robots.energy.record.DatasetResult.peak_power_w``: max over the run of the clipped DC power
for ``simulated``/``torque_based``, of the analyser's AC power for ``measured``) and the
standstill power at its two ends (the robot stands at the stop points between operations,
drawing its holding power there). From the same data set and the same simulated trace as
g(d), the peak is fitted as

    p̂(d) = c0 + c1·(d̲/d) + c2·(d̲/d)² + c3·(d̲/d)³,   c_k ≥ 0  [W],

with d̲ the sweep's fastest duration. Why this form: a rest-to-rest move slowed down by a
factor s = d/d̲ runs at speeds ∝ 1/s and accelerations ∝ 1/s² (AccSet) or keeps its
accelerations and lowers its cruise speed (v_tcp); its power terms are the holding and
friction floor (s⁰), gravity and viscous work τ·q̇ (1/s), inertial work M·q̈·q̇ (1/s³ when
the profile is time-scaled, 1/s when only the cruise speed falls) and copper loss ∝ τ² (1/s⁴
and lower); the four lowest powers cover all of these within a sweep's 2.5× span. With
c_k ≥ 0 every term is non-increasing and convex in d, so p̂ is non-increasing and convex: the
cap constraint p̂_i(d_i) ≤ P in the optimiser is convex. The fit is a non-negative least
squares (scipy ``nnls``, unique and without starting points), then scaled up by the largest
ratio of a sampled peak to the fit, so that p̂ is at or above every sampled peak of the sweep
(a cap on p̂ is then a cap on what was sampled; the scale is at most 1/(1 − the fit's
largest relative error), reported). Quality bar: the same as g's (:class:`sigfit.fit.QualityBar`,
R² ≥ 0.98 and largest relative error ≤ 5 % of the unscaled fit); a poorer fit is kept with
``quality = "poor"``, and still bounds its points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import nnls

from sigfit.errors import FitError, SigfitError
from sigfit.fit import QualityBar

#: The powers of d̲/d in p̂ (module docstring).
PEAK_POWERS = (0, 1, 2, 3)


@dataclass(frozen=True)
class PeakPower:
    """p̂(d) = Σ_k c_k·(d_ref/d)^k (module docstring) of one operation, and its standstill.

    Attributes:
        coefficients_w: (c0, c1, c2, c3) [W], all ≥ 0 (already scaled to bound the points).
        d_ref_s: the reference duration d̲ of the powers [s] (the sweep's fastest).
        d_min_s, d_max_s: the range of the fitted points [s].
        standstill_power_w: the largest power sampled at the ends of the sweep's points, where
            the robot stands still at its stop points [W].
        scale: the factor the NNLS fit was multiplied by to bound every point (≥ 1) [-].
        r2: R² of the unscaled fit [-]; max_rel_error: its largest relative error [-].
        quality: ``"good"`` or ``"poor"`` (below the bar).
    """

    coefficients_w: tuple[float, float, float, float]
    d_ref_s: float
    d_min_s: float
    d_max_s: float
    standstill_power_w: float = 0.0
    scale: float = 1.0
    r2: float = 1.0
    max_rel_error: float = 0.0
    quality: str = "good"

    def __post_init__(self) -> None:
        c = tuple(float(v) for v in self.coefficients_w)
        object.__setattr__(self, "coefficients_w", c)
        if len(c) != len(PEAK_POWERS) or not all(math.isfinite(v) and v >= 0.0 for v in c):
            raise SigfitError(
                f"peak power: coefficients_w {c} must be {len(PEAK_POWERS)} finite numbers >= 0 "
                "(a non-increasing, convex p̂)"
            )
        if not 0.0 < self.d_ref_s <= self.d_min_s <= self.d_max_s:
            raise SigfitError(
                f"peak power: need 0 < d_ref_s <= d_min_s <= d_max_s; got {self.d_ref_s!r}, "
                f"{self.d_min_s!r}, {self.d_max_s!r} s"
            )
        if not (math.isfinite(self.standstill_power_w) and self.standstill_power_w >= 0.0):
            raise SigfitError(
                f"peak power: standstill_power_w {self.standstill_power_w!r} must be finite >= 0"
            )
        if self.quality not in ("good", "poor"):
            raise SigfitError(f"peak power: quality {self.quality!r}; allowed good, poor")

    def power_w(self, duration_s: Any) -> Any:
        """p̂(d) [W]; a CasADi ``d`` gives an expression."""
        x = self.d_ref_s / duration_s
        return sum(c * x**k for c, k in zip(self.coefficients_w, PEAK_POWERS, strict=True))

    def to_dict(self) -> dict:
        return {
            "form": "inverse_power",
            "coefficients_w": list(self.coefficients_w),
            "d_ref_s": self.d_ref_s,
            "d_min_s": self.d_min_s,
            "d_max_s": self.d_max_s,
            "standstill_power_w": self.standstill_power_w,
            "scale": self.scale,
            "r2": self.r2,
            "max_rel_error": self.max_rel_error,
            "quality": self.quality,
        }

    @classmethod
    def from_dict(cls, data: dict) -> PeakPower:
        """The :meth:`to_dict` form (``form`` optional).

        Raises:
            SigfitError: another form, or a missing or bad field (named).
        """
        if data.get("form", "inverse_power") != "inverse_power":
            raise SigfitError(f"peak power: form {data.get('form')!r}; allowed 'inverse_power'")
        try:
            c = data["coefficients_w"]
            d_ref = float(data.get("d_ref_s", 1.0))
            d_min = float(data.get("d_min_s", d_ref))
            return cls(
                tuple(c),
                d_ref,
                d_min,
                float(data.get("d_max_s", d_min)),
                float(data.get("standstill_power_w", 0.0)),
                float(data.get("scale", 1.0)),
                float(data.get("r2", 1.0)),
                float(data.get("max_rel_error", 0.0)),
                str(data.get("quality", "good")),
            )
        except KeyError as e:
            raise SigfitError(f"peak power: missing field {e}") from e
        except (TypeError, ValueError) as e:
            raise SigfitError(f"peak power: {e}") from e


def fit_peak(
    durations_s: Any,
    peaks_w: Any,
    standstill_power_w: float = 0.0,
    bar: QualityBar | None = None,
) -> PeakPower:
    """Fit p̂(d) (module docstring) to a sweep's (duration, peak power) points.

    Args:
        durations_s, peaks_w: the points [s], [W]. Shape (n,), n ≥ 2.
        standstill_power_w: the largest standstill power sampled [W].
        bar: the quality bar (default: g's).

    Raises:
        FitError: fewer than 2 points, or a duration or peak that is not finite and > 0.
    """
    bar = QualityBar() if bar is None else bar
    d = np.asarray(durations_s, dtype=float).ravel()
    p = np.asarray(peaks_w, dtype=float).ravel()
    if d.size != p.size or d.size < 2:
        raise FitError(f"peak fit: {d.size} durations and {p.size} peaks; need >= 2 of each")
    bad = ~(np.isfinite(d) & np.isfinite(p) & (d > 0) & (p > 0))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise FitError(f"peak fit: point {k} (d = {d[k]!r} s, p = {p[k]!r} W) is not finite > 0")
    d_ref = float(d.min())
    basis = np.column_stack([(d_ref / d) ** k for k in PEAK_POWERS])
    # Relative least squares (each row divided by its peak): the bar is on relative errors.
    c, _ = nnls(basis / p[:, None], np.ones_like(p))
    fitted = basis @ c
    residual = p - fitted
    ss_tot = float(np.sum((p - p.mean()) ** 2))
    r2 = 1.0 - float(np.sum(residual**2)) / ss_tot if ss_tot > 0 else 1.0
    max_rel = float(np.max(np.abs(residual) / p))
    scale = max(1.0, float(np.max(p / np.maximum(fitted, 1e-300))))
    # As for g: a nearly constant sweep passes on its relative error alone (R² says nothing).
    good = bar.passes(r2, max_rel)
    return PeakPower(
        tuple(float(v) for v in c * scale),
        d_ref,
        d_ref,
        float(d.max()),
        float(standstill_power_w),
        scale,
        r2,
        max_rel,
        "good" if good else "poor",
    )
