"""Signatures: evaluation in NumPy and CasADi, inversion duration → parameter."""

from __future__ import annotations

import warnings

import casadi as ca
import numpy as np
import pytest

from sigfit import RangeError, Signature, SignatureQualityWarning, SyntheticEvaluator, operations
from sigfit.sweep import Sweep
from tests.sigfit.programs import spot_program


def test_numpy_and_casadi_agree(synthetic_signatures):
    d_sym = ca.SX.sym("d")
    for sig in synthetic_signatures.values():
        f = ca.Function(
            "g",
            [d_sym],
            [
                sig.casadi(d_sym),
                sig.casadi_derivative(d_sym),
                ca.jacobian(sig.casadi(d_sym), d_sym),
            ],
        )
        d = np.linspace(sig.d_min_s, sig.d_max_s, 25)
        for dk in d:
            g, dg, jac = (float(v) for v in f(dk))
            # Same formula in two libraries: only round-off separates them.
            assert g == pytest.approx(float(sig.energy_j(dk)), rel=1e-12)
            assert dg == pytest.approx(float(sig.denergy_dd(dk)), rel=1e-12, abs=1e-12 * abs(g))
            # CasADi's algorithmic derivative of g is the hand-written derivative.
            assert jac == pytest.approx(dg, rel=1e-12, abs=1e-12 * abs(g))
        # And the derivative is the derivative: central differences, step 1e-6 s.
        h = 1e-6
        fd = (sig.energy_j(d + h) - sig.energy_j(d - h)) / (2 * h)
        assert np.allclose(fd, sig.denergy_dd(d), rtol=1e-5, atol=1e-6 * np.max(sig.energy_j(d)))
    # MX symbols work too.
    d_mx = ca.MX.sym("d")
    sig = next(iter(synthetic_signatures.values()))
    val = ca.Function("g", [d_mx], [sig.casadi(d_mx)])(sig.d_min_s)
    assert float(val) == pytest.approx(float(sig.energy_j(sig.d_min_s)), rel=1e-12)


def test_signatures_fit_their_sweeps(synthetic_signatures):
    for sig in synthetic_signatures.values():
        assert sig.quality == "good", sig.message
        assert sig.r2 >= 0.98
        assert sig.d_min_s == pytest.approx(float(np.min(sig.sweep.durations_s["simulated"])))


def test_inversion_round_trips(synthetic_signatures):
    for sig in synthetic_signatures.values():
        values = np.asarray(sig.sweep.parameter_values)
        planned = np.asarray(sig.sweep.planned_durations_s)
        # At the sweep's own points: parameter → duration → parameter is exact (interpolant
        # through its nodes), up to the log/exp round-off.
        for p, d in zip(values, planned, strict=True):
            assert sig.duration_for_parameter(p) == pytest.approx(d, rel=1e-12)
            assert sig.parameter_for_duration(d) == pytest.approx(p, rel=1e-10)
        # Between them, the two interpolants are inverses of each other.
        for p in np.geomspace(values[-1], values[0], 17)[1:-1]:
            assert sig.parameter_for_duration(sig.duration_for_parameter(p)) == pytest.approx(
                p, rel=1e-9
            )


def test_inversion_reproduces_the_planner_between_points(synthetic_signatures):
    """The setting the inversion gives, planned again, lasts about the asked duration."""
    prog = spot_program()
    ev = SyntheticEvaluator()
    ops = {o.operation_id: o for o in operations(prog)}
    ctx = dict(zip(ops, ev.prepare(prog, tuple(ops.values())), strict=True))
    for (op_id, parameter), sig in synthetic_signatures.items():
        for d in np.linspace(sig.d_min_s, sig.d_max_s, 9)[1:-1]:
            p = sig.parameter_for_duration(d)
            d_planned = ev.plan(ops[op_id], ctx[op_id], parameter, p).duration_s
            # PCHIP between sweep points ~10 % apart in duration on a smooth d(p): the
            # interpolation error is a small fraction of the spacing; 1 % bounds it.
            assert d_planned == pytest.approx(d, rel=0.01), (op_id, parameter)


def test_outside_the_range_is_an_error(synthetic_signatures):
    sig = synthetic_signatures[("Tspot.op00", "v_tcp")]
    with pytest.raises(RangeError, match="outside its range"):
        sig.parameter_for_duration(sig.d_max_s * 1.01)
    with pytest.raises(RangeError, match="outside"):
        sig.duration_for_parameter(sig.sweep.parameter_values[0] * 2)


def test_poor_fit_warns_and_is_flagged():
    d = np.linspace(1.0, 2.0, 10)
    sweep = Sweep(
        "M.op00",
        "v_tcp",
        np.geomspace(2.0, 1.0, 10),
        d,
        {"simulated": d},
        {"simulated": 1000.0 - 400.0 * (d - 1.5) ** 2},
    )
    with pytest.warns(SignatureQualityWarning, match=r"M.op00/v_tcp: fit below .* R² ="):
        sig = Signature.from_sweep(sweep, "r")
    assert sig.quality == "poor"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        good = Sweep(
            "M.op00",
            "v_tcp",
            np.geomspace(2.0, 1.0, 10),
            d,
            {"simulated": d},
            {"simulated": 300.0 / d + 100.0 * d},
        )
        assert Signature.from_sweep(good, "r").quality == "good"


def test_inversion_never_leaves_the_swept_settings():
    """At the slow end of an AccSet sweep (100 % … 20 %) the inversion answers 20 exactly:
    exp(log 20) is 19.999999999999996, below AccSet's lowest 20 %, which the writer's
    MotionSettings refuses (Station A's R4.op01 in the demo stopped there)."""
    from robots.motion import MotionSettings

    acc = np.array([100.0, 75.0, 52.5, 38.1, 27.6, 20.0])
    d = np.array([3.0, 3.1, 3.3, 3.6, 4.0, 4.6])
    sweep = Sweep("M.op00", "acc", acc, d, {"simulated": d}, {"simulated": 300.0 / d + 100 * d})
    sig = Signature.from_sweep(sweep, "r")
    for duration, setting in ((d[-1], 20.0), (d[0], 100.0)):
        # the sweep's own end points: its own settings, bit for bit
        assert sig.parameter_for_duration(duration) == setting
    for duration in np.linspace(d[0], d[-1], 41):
        value = sig.parameter_for_duration(duration)
        assert 20.0 <= value <= 100.0
        MotionSettings(acc_percent=value)  # accepted: no error
