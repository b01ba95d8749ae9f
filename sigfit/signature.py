"""The energy signature of one operation: g(d) (3.1), its range, its sweep and its inversion."""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq

from sigfit.envelope import ENVELOPE, Envelope
from sigfit.errors import RangeError, SigfitError
from sigfit.fit import QualityBar, exp2_denergy_dd, exp2_energy_j, fit_exp2
from sigfit.operation import PARAMETER_UNITS
from sigfit.peak import PeakPower, fit_peak
from sigfit.sweep import Sweep

# Durations within this relative distance of the range's ends count as inside (float noise of
# a duration that was itself read from the sweep).
_RANGE_TOLERANCE = 1e-9


class SignatureQualityWarning(UserWarning):
    """A signature whose fit is below its quality bar (its figures are in the message)."""


@dataclass(frozen=True)
class Signature:
    """g(d) = ψ1·exp(ψ2·d) + ψ3·exp(ψ4·d) (3.1) of one operation, robot, parameter (or the
    envelope over several), data set.

    Attributes:
        robot: robot name.
        operation_id: the operation (:class:`sigfit.Operation`).
        parameter: the swept parameter (``"v_tcp"``, ``"v_ori"``, ``"acc"``, ``"ramp"``), or
            ``"envelope"``: fitted on the lower envelope over several parameters' sweeps
            (:mod:`sigfit.envelope`, thesis L225).
        dataset: the data set the curve was fitted on (``"simulated"`` by default).
        psi: (ψ1 [J], ψ2 [1/s], ψ3 [J], ψ4 [1/s]), ψ1, ψ3 ≥ 0.
        d_min_s, d_max_s: range of validity [s] (the fitted points' durations).
        sweep: all points of the sweep, every data set (an :class:`Envelope` for
            ``"envelope"``: the envelope's points, each with its parameter and value).
        rmse_j: fit RMSE [J]; r2: R² [-]; max_rel_error: largest relative error [-].
        quality: ``"good"`` or ``"poor"`` (below its bar; a warning was issued when fitted).
        message: the fit's figures.
        operation: where the operation stands (program path, module, lines, move kinds).
        provenance: esig version, model hash, seed ... (``robots.provenance.provenance``).
    """

    robot: str
    operation_id: str
    parameter: str
    dataset: str
    psi: tuple[float, float, float, float]
    d_min_s: float
    d_max_s: float
    sweep: Sweep | Envelope
    rmse_j: float
    r2: float
    max_rel_error: float
    quality: str
    message: str
    operation: dict = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        psi = tuple(float(p) for p in self.psi)
        object.__setattr__(self, "psi", psi)
        if len(psi) != 4 or not all(math.isfinite(p) for p in psi):
            raise SigfitError(f"signature {self.key}: psi {psi} must be 4 finite numbers")
        if psi[0] < 0.0 or psi[2] < 0.0:
            raise SigfitError(
                f"signature {self.key}: psi1 = {psi[0]!r}, psi3 = {psi[2]!r}; "
                "both must be >= 0 (convex g)"
            )
        if not 0.0 < self.d_min_s < self.d_max_s:
            raise SigfitError(
                f"signature {self.key}: range [{self.d_min_s!r}, {self.d_max_s!r}] s "
                "must satisfy 0 < d_min < d_max"
            )
        if self.quality not in ("good", "poor"):
            raise SigfitError(f"signature {self.key}: quality {self.quality!r}; allowed good, poor")
        if (self.parameter == ENVELOPE) != isinstance(self.sweep, Envelope):
            raise SigfitError(
                f"signature {self.key}: parameter {self.parameter!r} with a "
                f"{type(self.sweep).__name__}; an envelope signature has an Envelope"
            )
        if self.parameter not in PARAMETER_UNITS and self.parameter != ENVELOPE:
            raise SigfitError(
                f"signature {self.key}: parameter {self.parameter!r}; allowed "
                f"{', '.join(PARAMETER_UNITS)}"
            )
        if self.dataset not in self.sweep.energies_j:
            raise SigfitError(
                f"signature {self.key}: data set {self.dataset!r} not in its sweep "
                f"({', '.join(self.sweep.datasets)})"
            )

    @classmethod
    def from_sweep(
        cls,
        sweep: Sweep | Envelope,
        robot: str,
        dataset: str = "simulated",
        operation: dict | None = None,
        provenance: dict | None = None,
        bar: QualityBar | None = None,
    ) -> Signature:
        """Fit (3.1) to ``sweep``'s points of ``dataset``.

        A fit below ``bar`` still gives a Signature, with ``quality="poor"`` and a
        :class:`SignatureQualityWarning` carrying its figures; never a silent bad curve.

        Raises:
            SigfitError: the sweep has no points of ``dataset``; FitError: no fit possible.
        """
        if dataset not in sweep.energies_j:
            raise SigfitError(
                f"sweep {sweep.operation_id}/{sweep.parameter} has no data set "
                f"{dataset!r}; it has {', '.join(sweep.datasets) or 'none'}"
            )
        fit = fit_exp2(sweep.durations_s[dataset], sweep.energies_j[dataset], bar)
        sig = cls.of_fit(fit, sweep, robot, dataset, operation, provenance)
        if not fit.meets_bar:
            warnings.warn(
                f"signature {sig.key}: {fit.message}", SignatureQualityWarning, stacklevel=2
            )
        return sig

    @classmethod
    def of_fit(
        cls,
        fit,
        sweep: Sweep | Envelope,
        robot: str,
        dataset: str,
        operation: dict | None = None,
        provenance: dict | None = None,
    ) -> Signature:
        """The signature of an existing fit (:func:`sigfit.fit.fit_exp2`) of ``sweep``'s
        points of ``dataset``: its ψ, range and quality figures, no warning."""
        return cls(
            robot=robot,
            operation_id=sweep.operation_id,
            parameter=sweep.parameter,
            dataset=dataset,
            psi=tuple(fit.psi),
            d_min_s=fit.d_min_s,
            d_max_s=fit.d_max_s,
            sweep=sweep,
            rmse_j=fit.rmse_j,
            r2=fit.r2,
            max_rel_error=fit.max_rel_error,
            quality=fit.status,
            message=fit.message,
            operation=dict(operation or {}),
            provenance=dict(provenance or {}),
        )

    @property
    def key(self) -> str:
        return f"{self.robot}/{self.operation_id}/{self.parameter}"

    @property
    def parameter_unit(self) -> str:
        """The parameter's unit; "" for an envelope (each point has its parameter's)."""
        return PARAMETER_UNITS.get(self.parameter, "")

    # -- evaluation ----------------------------------------------------------------------

    def energy_j(self, duration_s):
        """g(d) (3.1) [J] at durations [s]; NumPy, scalar or array, also outside the range."""
        return exp2_energy_j(self.psi, duration_s)

    def denergy_dd(self, duration_s):
        """dg/dd [J/s] at durations [s]."""
        return exp2_denergy_dd(self.psi, duration_s)

    def casadi(self, d):
        """g(d) (3.1) as a CasADi expression of ``d`` (SX, MX or DM) [J]."""
        import casadi as ca  # lazily: evaluating in NumPy needs no CasADi

        return exp2_energy_j(self.psi, d, exp=ca.exp)

    def casadi_derivative(self, d):
        """dg/dd as a CasADi expression of ``d`` [J/s]."""
        import casadi as ca

        return exp2_denergy_dd(self.psi, d, exp=ca.exp)

    def in_range(self, duration_s: float) -> bool:
        tol = _RANGE_TOLERANCE * self.d_max_s
        return self.d_min_s - tol <= duration_s <= self.d_max_s + tol

    @functools.cached_property
    def peak_power(self) -> PeakPower | None:
        """p̂(d), the peak power against duration (:mod:`sigfit.peak`), fitted on the same
        sweep points and data set as g; None when the sweep recorded no peaks (a library
        made before peaks were recorded: re-run ``esig signatures``)."""
        peaks = self.sweep.peak_powers_w.get(self.dataset)
        if peaks is None:
            return None
        standstill = self.sweep.standstill_powers_w.get(self.dataset)
        return fit_peak(
            self.sweep.durations_s[self.dataset],
            peaks,
            0.0 if standstill is None else float(np.max(standstill)),
        )

    # -- inversion -----------------------------------------------------------------------

    @functools.cached_property
    def _inverses(self) -> dict[str, tuple[np.ndarray, np.ndarray, PchipInterpolator]]:
        return {}

    def _sweep_of(self, parameter: str | None):
        """The sweep of ``parameter`` (None: the signature's own; an envelope signature must
        name one)."""
        if self.parameter == ENVELOPE:
            if parameter is None:
                raise SigfitError(
                    f"signature {self.key}: an envelope signature inverts per parameter; "
                    f"name one of {', '.join(self.sweep.swept_parameters)}"
                )
            return self.sweep.sweep(parameter)
        if parameter not in (None, self.parameter):
            raise SigfitError(f"signature {self.key}: no sweep of {parameter!r}")
        return self.sweep

    def _inverse(self, parameter: str | None) -> tuple[np.ndarray, np.ndarray, PchipInterpolator]:
        """(planned durations strictly increasing, log parameter, their PCHIP) of the sweep of
        ``parameter`` (None: the signature's own; an envelope signature must name one).

        A point that is not slower than every faster setting before it (a planner whose
        duration is not monotone in the parameter) is left out: the inversion then answers
        with the fastest setting that reaches a duration.
        """
        sweep = self._sweep_of(parameter)
        key = sweep.parameter
        if key not in self._inverses:
            d = np.asarray(sweep.planned_durations_s, dtype=float)
            p = np.asarray(sweep.parameter_values, dtype=float)
            kept_d, kept_p = [d[0]], [p[0]]
            for dk, pk in zip(d[1:], p[1:], strict=True):
                if dk > kept_d[-1] * (1.0 + _RANGE_TOLERANCE):
                    kept_d.append(dk)
                    kept_p.append(pk)
            if len(kept_d) < 2:
                raise SigfitError(
                    f"signature {self.key}: fewer than 2 distinct planned durations of {key}"
                )
            nodes, log_p = np.array(kept_d), np.log(np.array(kept_p))
            self._inverses[key] = (nodes, log_p, PchipInterpolator(nodes, log_p, extrapolate=False))
        return self._inverses[key]

    def parameter_for_duration(self, duration_s: float, parameter: str | None = None) -> float:
        """The setting of the swept parameter that makes the operation last ``duration_s``.

        Monotone (PCHIP) interpolation of the sweep's planned durations against log(parameter),
        so a node of the sweep maps back exactly to its setting. On an envelope signature,
        ``parameter`` names the sweep (clipped to its range).

        Raises:
            RangeError: ``duration_s`` outside [d_min_s, d_max_s].
        """
        if not self.in_range(duration_s):
            raise RangeError(
                f"signature {self.key}: duration {duration_s!r} s outside its range "
                f"[{self.d_min_s:.6g}, {self.d_max_s:.6g}] s"
            )
        d, _, inverse = self._inverse(parameter)
        d_clipped = float(np.clip(duration_s, d[0], d[-1]))
        value = float(np.exp(inverse(d_clipped)))
        # exp(log p) can miss p by an ulp (exp(log 20) = 19.999999999999996, below AccSet's
        # 20 % floor): the answer stays within the settings the sweep ran.
        swept = np.asarray(self._sweep_of(parameter).parameter_values, dtype=float)
        return float(np.clip(value, swept.min(), swept.max()))

    def setting_for_duration(
        self, duration_s: float, parameters: Sequence[str] | None = None
    ) -> tuple[str, float]:
        """(parameter, value) that makes the operation last ``duration_s``.

        A single-parameter signature answers with its parameter and
        :meth:`parameter_for_duration`; an envelope signature with the parameter that achieved
        the envelope point nearest ``duration_s`` (planned durations; among the parameters
        whose own sweep reaches ``duration_s``, when one does) and that parameter's
        setting for ``duration_s`` on its own sweep. ``parameters``: those the caller can
        write (None: any); a single-parameter signature whose parameter is not among them is
        an error.

        Raises:
            RangeError: ``duration_s`` outside [d_min_s, d_max_s]; SigfitError: the
                parameter is not allowed.
        """
        if self.parameter == ENVELOPE:
            return self._envelope_setting(duration_s, parameters)
        if parameters is not None and self.parameter not in parameters:
            raise SigfitError(
                f"signature {self.key}: parameter {self.parameter} cannot be written here; "
                f"allowed {', '.join(parameters)}"
            )
        return self.parameter, self.parameter_for_duration(duration_s)

    def _envelope_setting(
        self, duration_s: float, parameters: Sequence[str] | None
    ) -> tuple[str, float]:
        env = self.sweep
        names = env.parameters
        allowed = [k for k, p in enumerate(names) if parameters is None or p in parameters]
        if not allowed:
            raise SigfitError(
                f"signature {self.key}: its envelope has points of {', '.join(set(names))}; "
                f"none can be written here (allowed {', '.join(parameters or ())})"
            )
        planned = env.planned_durations_s

        def reaches(name: str) -> bool:
            d = env.sweep(name).planned_durations_s
            return bool(d.min() <= duration_s <= d.max())

        # Of the parameters whose own sweep reaches d (else any), the nearest point's.
        allowed = [k for k in allowed if reaches(names[k])] or allowed
        k = min(allowed, key=lambda k: abs(planned[k] - duration_s))
        return names[k], self.parameter_for_duration(duration_s, names[k])

    def duration_for_parameter(self, value: float, parameter: str | None = None) -> float:
        """Planned duration [s] at a setting inside the sweep: the exact inverse of
        :meth:`parameter_for_duration` (root of its monotone interpolant, Brent's method).

        Raises:
            RangeError: ``value`` outside the swept settings.
        """
        d, log_p, inverse = self._inverse(parameter)
        lv = math.log(value) if value > 0 else -math.inf
        if not log_p[-1] - 1e-12 <= lv <= log_p[0] + 1e-12:
            raise RangeError(
                f"signature {self.key}: {parameter or self.parameter} = {value!r} "
                f"outside the swept [{math.exp(log_p[-1]):.6g}, {math.exp(log_p[0]):.6g}]"
            )
        lv = float(np.clip(lv, log_p[-1], log_p[0]))
        k = int(np.searchsorted(-log_p, -lv))  # log_p decreases along d
        if k < len(d) and log_p[k] == lv:
            return float(d[k])
        f = lambda x: float(inverse(x)) - lv  # noqa: E731
        return float(brentq(f, d[k - 1], d[k], xtol=1e-14 * d[k], rtol=1e-15))


# -- further energy forms (CTU-IIG's cells; tables from other tools) ----------------------


@dataclass(frozen=True)
class PolynomialEnergy:
    """g(d) = Σ_k c_k·d^k over integer degrees k, negative ones included [J].

    CTU-IIG's robotic-cell data sets (Bukata et al., IEEE TII 13(1), 2017) give a movement's
    energy as a/d + b + c·d: ``PolynomialEnergy(((-1, a), (0, b), (1, c)))``. Durations must be
    > 0 where a negative degree appears.

    Attributes:
        terms: (degree k, coefficient c_k [J/s^k]) pairs, degrees unique, sorted on
            construction.
    """

    terms: tuple[tuple[int, float], ...]

    def __post_init__(self) -> None:
        terms = []
        for k, c in self.terms:
            if isinstance(k, bool) or not isinstance(k, int | np.integer):
                raise SigfitError(f"polynomial energy: degree {k!r} is not an integer")
            c = float(c)
            if not math.isfinite(c):
                raise SigfitError(f"polynomial energy: coefficient of d^{k} is {c!r}")
            terms.append((int(k), c))
        degrees = [k for k, _ in terms]
        if not terms or len(set(degrees)) != len(degrees):
            raise SigfitError(f"polynomial energy: degrees {degrees} must be unique, at least one")
        object.__setattr__(self, "terms", tuple(sorted(terms)))

    def energy_j(self, duration_s):
        """g(d) [J] at durations [s] (NumPy, scalar or array)."""
        d = np.asarray(duration_s, dtype=float)
        return sum(c * d**k for k, c in self.terms)

    def denergy_dd(self, duration_s):
        """g'(d) = Σ k·c_k·d^(k−1) [J/s]."""
        d = np.asarray(duration_s, dtype=float)
        return sum(k * c * d ** (k - 1) for k, c in self.terms if k != 0) + 0.0 * d

    def d2energy_dd2(self, duration_s):
        """g''(d) = Σ k(k−1)·c_k·d^(k−2) [J/s²]."""
        d = np.asarray(duration_s, dtype=float)
        return sum(k * (k - 1) * c * d ** (k - 2) for k, c in self.terms if k not in (0, 1)) + (
            0.0 * d
        )

    def is_convex_on(self, d_min_s: float, d_max_s: float) -> bool:
        """g'' ≥ 0 on [d_min, d_max] (0 < d_min): d^m·g''(d), m = 2 − (lowest degree), is an
        ordinary polynomial with the sign of g''; it is checked at both ends and between its
        real roots inside the interval."""
        if not 0.0 < d_min_s <= d_max_s:
            raise SigfitError(f"polynomial energy: range [{d_min_s}, {d_max_s}] needs 0 < d_min")
        shift = 2 - min(k for k, _ in self.terms)
        coeff = {k - 2 + shift: k * (k - 1) * c for k, c in self.terms if k not in (0, 1)}
        if not coeff or all(v == 0.0 for v in coeff.values()):
            return True
        poly = np.zeros(max(coeff) + 1)
        for p, v in coeff.items():
            poly[p] = v
        roots = np.roots(poly[::-1]) if np.count_nonzero(poly[1:]) else np.array([])
        real = sorted(
            r.real
            for r in roots
            if abs(r.imag) < 1e-12 * max(1.0, abs(r)) and d_min_s < r.real < d_max_s
        )
        nodes = [d_min_s, *real, d_max_s]
        probes = nodes + [0.5 * (a + b) for a, b in zip(nodes[:-1], nodes[1:], strict=True)]
        scale = max(abs(v) for v in coeff.values())
        values = np.polynomial.polynomial.polyval(np.array(probes), poly)
        return bool(np.all(values >= -1e-12 * scale * max(1.0, d_max_s) ** max(coeff)))

    def casadi(self, d):
        """g(d) as a CasADi expression of ``d`` [J]."""
        return sum(c * d**k for k, c in self.terms)

    def casadi_derivative(self, d):
        return sum(k * c * d ** (k - 1) for k, c in self.terms if k != 0)


@dataclass(frozen=True)
class PiecewiseLinearEnergy:
    """g(d) linear between table points (d_j, E_j), extended beyond the ends by the end slopes.

    Attributes:
        durations_s: d_j [s], strictly increasing, at least 2.
        energies_j: E_j [J] at d_j.
    """

    durations_s: tuple[float, ...]
    energies_j: tuple[float, ...]

    def __post_init__(self) -> None:
        d = tuple(float(v) for v in self.durations_s)
        e = tuple(float(v) for v in self.energies_j)
        if len(d) < 2 or len(d) != len(e):
            raise SigfitError(
                f"piecewise energy: {len(d)} durations and {len(e)} energies; need the same "
                "number, at least 2"
            )
        if not all(math.isfinite(v) for v in d + e):
            raise SigfitError("piecewise energy: durations and energies must be finite")
        if any(b <= a for a, b in zip(d[:-1], d[1:], strict=True)):
            raise SigfitError(f"piecewise energy: durations {list(d)} are not strictly increasing")
        object.__setattr__(self, "durations_s", d)
        object.__setattr__(self, "energies_j", e)

    @property
    def slopes_j_per_s(self) -> np.ndarray:
        """Slope of each segment [J/s]. Shape (n_points − 1,)."""
        return np.diff(self.energies_j) / np.diff(self.durations_s)

    def energy_j(self, duration_s):
        d = np.asarray(duration_s, dtype=float)
        xs, ys, s = np.array(self.durations_s), np.array(self.energies_j), self.slopes_j_per_s
        inner = np.interp(d, xs, ys)
        below = ys[0] + s[0] * (d - xs[0])
        above = ys[-1] + s[-1] * (d - xs[-1])
        return np.where(d < xs[0], below, np.where(d > xs[-1], above, inner))

    def denergy_dd(self, duration_s):
        """g'(d) [J/s]: the slope of the segment d lies in (at a breakpoint, the right one)."""
        d = np.asarray(duration_s, dtype=float)
        k = np.clip(
            np.searchsorted(self.durations_s, d, side="right") - 1, 0, len(self.slopes_j_per_s) - 1
        )
        return self.slopes_j_per_s[k]

    def is_convex_on(self, d_min_s: float | None = None, d_max_s: float | None = None) -> bool:
        """Slopes non-decreasing (to 1e-12 of the largest slope: rounding of the table)."""
        s = self.slopes_j_per_s
        tol = 1e-12 * max(1.0, float(np.max(np.abs(s))))
        return bool(np.all(np.diff(s) >= -tol))

    def casadi(self, d):
        """g(d) as a CasADi expression: the maximum of the segments' lines, exact for a convex
        table (the only kind the optimisers take).

        Raises:
            SigfitError: the table is not convex.
        """
        import casadi as ca

        if not self.is_convex_on():
            raise SigfitError("piecewise energy: a non-convex table has no max-of-lines form")
        lines = [
            e + s * (d - x)
            for x, e, s in zip(self.durations_s, self.energies_j, self.slopes_j_per_s, strict=False)
        ]
        out = lines[0]
        for line in lines[1:]:
            out = ca.fmax(out, line)
        return out
