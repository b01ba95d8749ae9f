"""Envelope signatures: the cheapest parameter per duration, and the setting that achieves it."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from sigfit import SignatureLibrary, SyntheticEvaluator, operations, run_batch, sweep_operation
from sigfit.envelope import ENVELOPE, Envelope, envelope_mask
from sigfit.errors import LibraryError
from sigfit.signature import Signature
from sigfit.sweep import FLAT_FRACTION, Sweep
from tests.sigfit.programs import spot_program

PARAMS = ("v_tcp", "v_ori", "acc", "ramp")


@pytest.fixture(scope="module")
def sweeps():
    """Per operation of spot_program() on the synthetic robot, its four parameters' sweeps."""
    prog = spot_program()
    ev = SyntheticEvaluator()
    ops = operations(prog)
    out = {}
    for op, ctx in zip(ops, ev.prepare(prog, ops), strict=True):
        out[op.operation_id] = (op, ctx, [sweep_operation(op, ev, p, ctx, seed=3) for p in PARAMS])
    return ev, out


def _curve(sweep, dataset="simulated"):
    d, e = sweep.durations_s[dataset], sweep.energies_j[dataset]
    order = np.argsort(d)
    return d[order], e[order]


def test_envelope_is_never_above_another_parameters_sweep(sweeps):
    _, by_op = sweeps
    for op_id, (_, _, op_sweeps) in by_op.items():
        ok = [s for s in op_sweeps if s.status == "ok"]
        env = Envelope(op_id, "simulated", tuple(ok))
        d_env, e_env = env.durations_s["simulated"], env.energies_j["simulated"]
        assert np.all(np.diff(d_env) >= 0.0)
        k_min = int(np.argmin(e_env))
        d_min_e, p_min_e = d_env[k_min], env.parameters[k_min]
        slowed = d_min_e > d_env[0] * (1.0 + FLAT_FRACTION)  # a slowed-down minimum
        for k, (name, d, e) in enumerate(zip(env.parameters, d_env, e_env, strict=True)):
            if slowed and k > k_min:
                continue  # past a slowed-down minimum: the minimum's own rise, all of it

            for s in ok:
                d_q, e_q = _curve(s)
                if s.parameter != name and d_q[0] <= d <= d_q[-1]:
                    # Exact: an envelope point is not above any other parameter's sweep
                    # (linear between its points) at its duration.
                    assert e <= np.interp(d, d_q, e_q), (op_id, name, d)
        # Completeness: every swept point not above another sweep is on the envelope (the
        # programmed point, shared by all sweeps, once), up to its energy minimum; past a
        # slowed-down minimum every point of the minimum's parameter, and past a minimum at
        # the fastest duration the points not above another sweep.
        if slowed:
            assert all(p == p_min_e for p in env.parameters[k_min:])
        expected = set()
        for s in ok:
            for d, e in zip(s.durations_s["simulated"], s.energies_j["simulated"], strict=True):
                above = any(
                    q.parameter != s.parameter
                    and _curve(q)[0][0] <= d <= _curve(q)[0][-1]
                    and np.interp(d, *_curve(q)) < e
                    for q in ok
                )
                if d > d_min_e and slowed:
                    if s.parameter == p_min_e:
                        expected.add((float(d), float(e)))
                elif not above:
                    expected.add((float(d), float(e)))
        assert set(zip(d_env.tolist(), e_env.tolist(), strict=True)) == expected, op_id
        assert env.n_points == len(expected)


def _sweep(parameter, values, d, e):
    d, e = np.array(d), np.array(e)
    return Sweep(
        "S.op00", parameter, np.array(values), d, {"simulated": d}, {"simulated": e}, status="ok"
    )


def test_envelope_keeps_enough_points_on_station_a_shapes():
    # Two sweeps of Station A (demo, 6 points) whose envelopes had 2 and 3 points, too few
    # for the 4-parameter curve (3.1). R1.op03: v_tcp's first point (the cap 1.25 m/s, the
    # end of its flat stretch) is 13 ms *faster* than the programmed v2500 that acc starts
    # from, so acc's programmed point looked like a slowed-down minimum and the rest was cut.
    acc = _sweep(
        "acc",
        [100, 52.5, 38.1, 27.6, 20],
        [3.821, 3.999, 4.319, 4.636, 5.023],
        [2399, 2424, 2487, 2560, 2656],
    )
    v = _sweep(
        "v_tcp",
        [1.25, 0.754, 0.535, 0.38, 0.27, 0.191],
        [3.808, 3.884, 4.173, 4.874, 6.001, 7.622],
        [2407, 2400, 2436, 2605, 2909, 3368],
    )
    env = Envelope("S.op00", "simulated", (v, acc))
    # The minimum (2399 J at 3.821 s) is within FLAT_FRACTION of the fastest (3.808 s): the
    # whole envelope stays, the points no other sweep undercuts: 3.808, 3.821, 3.884 (v_tcp
    # 2400 J < acc's 2408 J there), then v_tcp's 4.173 ... 7.622 (acc dearer where it reaches).
    assert env.durations_s["simulated"].tolist() == [
        3.808,
        3.821,
        3.884,
        4.173,
        4.874,
        6.001,
        7.622,
    ]
    # R3.op09: the minimum is acc's 3.858 s (2.6 % slower than the fastest); past it v_tcp is
    # cheaper where both reach, which left the minimum's parameter nothing. All of acc's own
    # rise is kept.
    acc = _sweep(
        "acc",
        [100, 72.5, 52.5, 38.1, 27.6, 20],
        [3.759, 3.858, 4.054, 4.414, 4.755, 5.179],
        [1642, 1623, 1645, 1714, 1782, 1876],
    )
    v = _sweep(
        "v_tcp",
        [0.625, 0.398, 0.313, 0.246, 0.193, 0.152],
        [3.769, 4.195, 4.701, 5.414, 6.332, 7.512],
        [1634, 1638, 1735, 1930, 2194, 2542],
    )
    env = Envelope("S.op00", "simulated", (v, acc))
    assert env.durations_s["simulated"].tolist() == [
        3.759,
        3.769,
        3.858,
        4.054,
        4.414,
        4.755,
        5.179,
    ]
    assert env.parameters[2:] == ("acc",) * 5
    sig = Signature.from_sweep(env, "irb6640")
    # Its minimum is where the sweep's is (the fit follows the points; 1 % of the duration).
    grid = np.linspace(sig.d_min_s, sig.d_max_s, 2001)
    assert grid[np.argmin(sig.energy_j(grid))] == pytest.approx(3.858, rel=0.01)


def test_envelope_mask_small_case():
    # Two parameters from a shared programmed point (1 s, 10 J): b is cheaper at 1.5 s, a at
    # 2 s (b's interpolation there: 10.5 J > 9 J), and b's 3 s point is beyond a's reach.
    p = ["a", "a", "a", "b", "b", "b"]
    d = [1.0, 1.5, 2.0, 1.0, 1.5, 3.0]
    e = [10.0, 9.5, 9.0, 10.0, 8.0, 13.0]
    assert envelope_mask(p, d, e).tolist() == [True, False, True, False, True, True]


def test_acc_is_picked_where_it_is_cheaper(sweeps):
    # On the synthetic robot lowering AccSet Acc also lowers the acceleration-loss term
    # c_acc·L·acc, so over the durations acc reaches it is cheaper than v_tcp at equal d.
    ev, by_op = sweeps
    op, ctx, op_sweeps = by_op["Tspot.op00"]
    v, acc = op_sweeps[0], op_sweeps[2]
    env = Envelope(op.operation_id, "simulated", (v, acc))
    sig = Signature.from_sweep(env, "synthetic")
    assert sig.parameter == ENVELOPE and set(env.parameters) == {"v_tcp", "acc"}
    d_acc = acc.planned_durations_s
    picked_acc = 0
    for d in np.linspace(sig.d_min_s, sig.d_max_s, 41)[1:-1]:
        name, value = sig.setting_for_duration(float(d))
        if name != "acc":
            continue
        picked_acc += 1
        assert d_acc[0] <= d <= d_acc[-1]
        # The independent check: run both parameters at the duration d through the robot.
        v_value = Signature.from_sweep(v, "synthetic").parameter_for_duration(float(d))
        e_acc = ev.run(ev.plan(op, ctx, "acc", value), 0)["simulated"]
        e_v = ev.run(ev.plan(op, ctx, "v_tcp", v_value), 0)["simulated"]
        # Same duration to the inversion's accuracy (PCHIP between sweep nodes: 2 %) ...
        assert e_acc.duration_s == pytest.approx(d, rel=0.02)
        assert e_v.duration_s == pytest.approx(d, rel=0.02)
        # ... and acc is the cheaper one.
        assert e_acc.energy_j < e_v.energy_j, d
    assert picked_acc >= 10  # acc reaches most of the range (it spans 2.15-3.88 s)
    # Past acc's reach only v_tcp can slow the operation down.
    if sig.d_max_s > d_acc[-1] * 1.01:
        assert sig.setting_for_duration(sig.d_max_s)[0] == "v_tcp"
    # A caller that can write only speed data gets v_tcp.
    assert sig.setting_for_duration(0.5 * (d_acc[0] + d_acc[-1]), ("v_tcp",))[0] == "v_tcp"


def test_batch_envelopes_round_trip_and_old_versions(tmp_path):
    prog = spot_program()
    res = run_batch(
        [prog],
        SyntheticEvaluator(),
        tmp_path / "lib.h5",
        ("v_tcp", "acc"),
        workers=1,
        progress=None,
    )
    lib = res.library
    envs = [s for s in lib if s.parameter == ENVELOPE]
    assert len(envs) == len(operations(prog))
    for s in envs:
        # The envelope is fitted: its range is that of the envelope's points.
        assert s.d_min_s == pytest.approx(float(s.sweep.durations_s["simulated"].min()))
        assert lib.get("synthetic", s.operation_id) is s  # the default for a station
    loaded = SignatureLibrary.load(tmp_path / "lib.h5")
    assert loaded == lib
    for a, b in zip(loaded, lib, strict=True):
        if a.parameter == ENVELOPE:
            assert a.sweep.parameters == b.sweep.parameters
    lib.save_json(tmp_path / "t.json")
    assert SignatureLibrary.load_json(tmp_path / "t.json") == lib
    # Versions 1 and 2 (v_tcp scaled every move by one factor, not a cap) and unknown ones
    # are refused in one line.
    run_batch([prog], SyntheticEvaluator(), tmp_path / "v1.h5", workers=1, progress=None)
    for version in (1, 2, 4):
        with h5py.File(tmp_path / "v1.h5", "r+") as f:
            f.attrs["schema_version"] = version
        with pytest.raises(LibraryError, match=rf"v1\.h5: format .* version {version}; expect"):
            SignatureLibrary.load(tmp_path / "v1.h5")
        with pytest.raises(LibraryError) as e:
            SignatureLibrary.load(tmp_path / "v1.h5")
        assert "\n" not in str(e.value)
