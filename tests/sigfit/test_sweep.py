"""Sweep grids: from the fastest setting down to about span × the fastest duration."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sigfit import SweepError, SyntheticEvaluator, operations, sweep_operation
from tests.sigfit.programs import spot_program, target


@pytest.fixture(scope="module")
def setup():
    prog = spot_program()
    ev = SyntheticEvaluator()
    ops = operations(prog)
    return prog, ev, ops, ev.prepare(prog, ops)


@pytest.mark.parametrize("parameter", ["v_tcp", "v_ori", "ramp"])
def test_grid_spans_to_the_target(setup, parameter):
    _, ev, ops, ctx = setup
    for op, c in zip(ops, ctx, strict=True):
        sweep = sweep_operation(op, ev, parameter, c, n_points=12, span=2.5, stop_rise=None)
        d = sweep.planned_durations_s
        # Fastest first, durations increasing as the parameter falls.
        assert np.all(np.diff(sweep.parameter_values) < 0) and np.all(np.diff(d) > 0)
        assert sweep.n_points == 12
        # The first point is as fast as the program's own setting (within the 0.5 % that
        # counts as "not binding"); the last reaches 2.5 × within the grid's interpolation error.
        d_prog = ev.plan(op, c, parameter, op.reference_value(parameter)).duration_s
        assert d[0] == pytest.approx(d_prog, rel=5e-3)
        assert d[-1] / d[0] == pytest.approx(2.5, rel=0.05)
        # Geometric in the parameter after the first point, but for points moved by at most
        # half a step onto scan points (_reuse_scan_points): every log-step within half a step
        # of the common one (the median; scan points lie ≥ log √2.5 = 0.46 apart, several
        # steps, so no two adjacent points both moved).
        steps = -np.diff(np.log(sweep.parameter_values[1:]))
        assert np.all(np.abs(steps - np.median(steps)) <= 0.5 * np.median(steps) + 1e-12)


def test_acc_sweep_stops_at_the_controller_floor(setup):
    _, ev, ops, ctx = setup
    sweep = sweep_operation(ops[0], ev, "acc", ctx[0], stop_rise=None)
    assert sweep.parameter_values[0] == 100.0
    assert sweep.parameter_values[-1] == pytest.approx(20.0)  # AccSet floor, RAPID.md
    assert sweep.planned_durations_s[-1] < 2.5 * sweep.planned_durations_s[0]


def test_flat_speed_region_is_skipped(setup):
    """A programmed v7000 on a move the robot caps at 2 m/s: the sweep starts near the cap."""
    _, ev, ops, ctx = setup
    fast = dataclasses.replace(
        ops[1].moves[0], speed=dataclasses.replace(ops[1].moves[0].speed, v_tcp_m_s=7.0)
    )
    op = dataclasses.replace(ops[1], instructions=(fast,))
    sweep = sweep_operation(op, ev, "v_tcp", ctx[1], stop_rise=None)
    d = sweep.planned_durations_s
    assert sweep.parameter_values[0] < op.reference_value("v_tcp")
    # No two points on the flat stretch: the second point is already slower than the first.
    assert d[1] > d[0] * 1.005


def test_early_stop_once_minimum_is_clear(setup):
    _, ev, ops, ctx = setup
    sweep = sweep_operation(ops[1], ev, "v_tcp", ctx[1], stop_rise=0.10)
    e = sweep.energies_j["simulated"]
    if sweep.n_points < 12:
        k = int(np.argmin(e))
        assert k <= sweep.n_points - 3 and np.all(e[-2:] > 1.10 * e[k])
        assert "energy minimum clear" in sweep.message


def test_insensitive_parameter_is_reported(setup):
    prog, ev, ops, ctx = setup
    # A pure translation: the reorientation speed has nothing to limit.
    op = ops[1]
    start = prog.instructions[op.start_index]
    same_ori = dataclasses.replace(
        op.moves[0], target=target(*op.moves[0].target.frame.position_m, 0.0)
    )
    op = dataclasses.replace(op, instructions=(same_ori,))
    ctx_same = (np.asarray(start.target.frame.position_m), np.array([1.0, 0.0, 0.0, 0.0]))
    sweep = sweep_operation(op, ev, "v_ori", ctx_same)
    assert sweep.status == "insensitive" and "insensitive" in sweep.message
    assert sweep.energies_j == {}


def test_same_seed_same_numbers(setup):
    _, ev, ops, ctx = setup
    a = sweep_operation(ops[0], ev, "v_tcp", ctx[0], seed=3)
    b = sweep_operation(ops[0], ev, "v_tcp", ctx[0], seed=3)
    c = sweep_operation(ops[0], ev, "v_tcp", ctx[0], seed=4)
    assert a.to_dict() == b.to_dict()
    assert not np.array_equal(a.energies_j["measured"], c.energies_j["measured"])


def test_bad_arguments(setup):
    _, ev, ops, ctx = setup
    with pytest.raises(SweepError, match=">= 4 points"):
        sweep_operation(ops[0], ev, "v_tcp", ctx[0], n_points=3)
    with pytest.raises(SweepError, match="span"):
        sweep_operation(ops[0], ev, "v_tcp", ctx[0], span=1.0)


def test_scan_points_are_reused_within_half_a_step():
    """_reuse_scan_points on random grids: the grid stays decreasing, its last point stays,
    every moved point is a scan point within half a step of where it was, and every scan
    point inside the range whose nearest grid point was within half a step took its place
    (unless another scan point had taken it)."""
    from sigfit.sweep import _reuse_scan_points

    rng = np.random.default_rng(5)
    for _ in range(300):
        n = int(rng.integers(3, 13))
        hi, lo = rng.uniform(1.0, 3.0), rng.uniform(0.05, 0.9)
        step = np.log(hi / lo) / (n - 1)
        grid0 = np.geomspace(hi, lo, n)[1:]
        scanned = np.sort(rng.uniform(0.5 * lo, 1.5 * hi, int(rng.integers(0, 6))))[::-1]
        grid = grid0.copy()
        _reuse_scan_points(grid, scanned, step)
        assert np.all(np.diff(grid) < 0) and grid[-1] == grid0[-1]
        moved = grid != grid0
        assert set(grid[moved]) <= set(scanned)
        assert np.all(np.abs(np.log(grid[moved] / grid0[moved])) <= 0.5 * step + 1e-12)
        for c in scanned:
            if not grid0[-1] < c < grid0[0] * np.exp(step):
                continue
            k = int(np.argmin(np.abs(np.log(grid0[:-1] / c))))
            if abs(np.log(grid0[k] / c)) <= 0.5 * step:
                assert grid[k] in scanned  # c itself, or an earlier scan point as near


def test_a_sweep_plans_fewer_settings_than_it_scans_and_sweeps():
    """The reuse is real: the sweep's points include scan points beyond its first (counted on
    a recording evaluator), so the sweep plans fewer distinct settings than scan + points."""
    prog = spot_program()
    ev = SyntheticEvaluator()
    ops = operations(prog)
    ctx = ev.prepare(prog, ops)
    scanned: list[float] = []
    scan = ev.scan_duration_s

    class Recording(SyntheticEvaluator):
        def scan_duration_s(self, operation, context, parameter, value):
            scanned.append(value)
            return scan(operation, context, parameter, value)

    rec = Recording()
    reused = 0
    for op, c in zip(ops, ctx, strict=True):
        for parameter in ("v_tcp", "acc"):
            scanned.clear()
            sweep = sweep_operation(op, rec, parameter, c, n_points=12, stop_rise=None)
            reused += len(set(sweep.parameter_values[1:]) & set(scanned))
    assert reused > 0


def test_aimed_scan_step_reaches_a_power_law_target_in_one_step():
    """_aimed_step on an exact power law d = c·p^−α (random c, α, target): from two binding
    points the aimed factor lands on the target × _AIM_BEYOND (to round-off) when that is
    within [ratio, ratio²]; otherwise it is clamped there; and before two points bind it is
    the fixed ratio."""
    from sigfit.sweep import _AIM_BEYOND, _aimed_step

    rng = np.random.default_rng(11)
    for _ in range(500):
        c, alpha, ratio = rng.uniform(0.5, 3.0), rng.uniform(0.2, 1.5), rng.uniform(1.2, 2.0)
        p = [2.0, 2.0 / ratio, 2.0 / ratio**2]
        d = [c * 2.0**-alpha] + [c * x**-alpha for x in p[1:]]
        d_target = d[2] * rng.uniform(1.01, 6.0)
        step = _aimed_step(p, d, d_target, 1e-9, ratio)
        aim = (_AIM_BEYOND * d_target / d[2]) ** (1.0 / alpha)
        assert ratio <= step <= ratio * ratio + 1e-12
        if ratio < aim < ratio * ratio:
            # on the law itself the aimed setting's duration is the target × _AIM_BEYOND
            assert c * (p[2] / step) ** -alpha == pytest.approx(_AIM_BEYOND * d_target, rel=1e-9)
        else:
            assert step == pytest.approx(min(max(aim, ratio), ratio * ratio), rel=1e-12)
        # a first step, or a last step that did not bind (flat), keeps the fixed ratio
        assert _aimed_step(p[:1], d[:1], d_target, 1e-9, ratio) == ratio
        assert _aimed_step(p, [d[0], d[0], d[0]], d_target, 1e-9, ratio) == ratio
