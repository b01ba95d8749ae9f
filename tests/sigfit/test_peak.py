"""Peak-power signatures p̂(d) (sigfit/peak.py): recovery, monotonicity, bound, storage."""

from __future__ import annotations

import numpy as np
import pytest

from sigfit import Signature, SyntheticEvaluator, operations, sweep_operation
from sigfit.errors import FitError, SigfitError
from sigfit.journal import JournalEntry
from sigfit.peak import PeakPower, fit_peak
from sigfit.sweep import Sweep
from tests.sigfit.programs import spot_program


def test_fit_recovers_known_coefficients():
    """Points exactly on the model: NNLS returns its coefficients (the basis is full rank on
    12 distinct durations), and the bound needs no scale-up."""
    c_true = (800.0, 0.0, 2500.0, 400.0)
    d = np.linspace(0.8, 2.0, 12)
    p = PeakPower(c_true, 0.8, 0.8, 2.0).power_w(d)
    fit = fit_peak(d, p)
    # 1e-9 relative: the least squares of an exact, well-conditioned system, to round-off
    assert fit.coefficients_w == pytest.approx(c_true, rel=1e-9, abs=1e-6)
    assert fit.scale == pytest.approx(1.0, abs=1e-12)
    assert fit.quality == "good" and fit.r2 == pytest.approx(1.0, abs=1e-12)


def test_fit_is_non_increasing_convex_and_bounds_noisy_points(rng):
    """Noisy, locally rising data: p̂ is still non-increasing and convex on a dense grid
    (c_k ≥ 0 by construction) and lies on or above every sampled peak."""
    d = np.linspace(1.0, 2.5, 15)
    p = (500.0 + 3000.0 / d**2) * (1.0 + 0.03 * rng.standard_normal(d.size))
    fit = fit_peak(d, p, standstill_power_w=120.0)
    grid = np.linspace(d[0], d[-1], 2001)
    values = fit.power_w(grid)
    assert np.all(np.diff(values) <= 0.0)  # exact: a sum of non-increasing terms
    assert np.all(np.diff(values, 2) >= -1e-9 * values[:-2])  # convex up to round-off
    assert np.all(fit.power_w(d) >= p * (1.0 - 1e-12))  # the scale-up makes it a bound
    # p/p̂ = 1/(1 − (p − p̂)/p): the scale is at most 1/(1 − the unscaled largest error)
    assert 1.0 <= fit.scale <= 1.0 / (1.0 - fit.max_rel_error) + 1e-12
    assert fit.standstill_power_w == 120.0


def test_fit_refuses_bad_points():
    with pytest.raises(FitError, match="point 1"):
        fit_peak([1.0, 2.0, 3.0], [10.0, float("nan"), 5.0])
    with pytest.raises(FitError, match="need >= 2"):
        fit_peak([1.0], [10.0])
    with pytest.raises(SigfitError, match="coefficients_w"):
        PeakPower((1.0, -1.0, 0.0, 0.0), 1.0, 1.0, 2.0)


def test_synthetic_sweep_peak_recovers_the_robots_constants():
    """One SpotL move, swept over AccSet: the synthetic robot's peak is
    P_hold + k_peak·(c_kin·L² + c_ori·θ²)/T² (sigfit/synthetic.py), so p̂ must come out as
    c0 = P_hold and c2 = k_peak·(c_kin·L² + c_ori·θ²)/d̲², c1 = c3 = 0."""
    prog = spot_program()
    ev = SyntheticEvaluator()
    ops = operations(prog)
    ctx = ev.prepare(prog, ops)
    k = next(i for i, op in enumerate(ops) if len(op.instructions) == 1)
    sweep = sweep_operation(ops[k], ev, "acc", ctx[k], seed=3)
    sig = Signature.from_sweep(sweep, ev.robot_name)
    peak = sig.peak_power
    d = sweep.durations_s["simulated"]
    p = sweep.peak_powers_w["simulated"]
    # the swept points themselves satisfy the law: (p − P_hold)·T² is one constant
    inertial = (p - ev.hold_power_w) * d**2
    assert np.ptp(inertial) <= 1e-9 * inertial.max()
    c2 = inertial[0] / peak.d_ref_s**2
    # 1e-6: NNLS on exact data, four columns, a 2.5x duration span
    assert peak.coefficients_w == pytest.approx((ev.hold_power_w, 0.0, c2, 0.0), rel=1e-6, abs=1e-3)
    assert peak.standstill_power_w == ev.hold_power_w
    # measured adds the idle power to both
    assert np.allclose(sweep.peak_powers_w["measured"] - p, ev.idle_power_w, rtol=0, atol=1e-9)


def test_peaks_survive_the_journal_and_old_sweeps_have_none(synthetic_signatures):
    sig = next(iter(synthetic_signatures.values()))
    sweep = sig.sweep
    back = JournalEntry.from_json(
        JournalEntry(key="k", sweep=sweep, error="FitError: none").to_json()
    ).sweep
    for name in sweep.datasets:
        assert np.array_equal(back.peak_powers_w[name], sweep.peak_powers_w[name])
    data = sweep.to_dict()
    del data["peak_powers_w"], data["standstill_powers_w"]  # a journal from before peaks
    old = Sweep.from_dict(data)
    assert old.peak_powers_w == {}
    assert Signature.from_sweep(old, sig.robot).peak_power is None


def test_peak_power_dict_round_trip():
    peak = fit_peak([1.0, 1.5, 2.0], [900.0, 600.0, 500.0], 50.0)
    assert PeakPower.from_dict(peak.to_dict()) == peak
    with pytest.raises(SigfitError, match="form"):
        PeakPower.from_dict({"form": "exp2", "coefficients_w": [1, 0, 0, 0]})
