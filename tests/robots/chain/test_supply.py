"""The DC link: energy balance, an independent fine-step reference, rectifier, bleeder."""

from __future__ import annotations

import numpy as np
import pytest

from robots import load_robot
from robots.chain.supply import (
    DcLinkError,
    brake_release_mask,
    integrate_dc_link,
    simulate_supply,
    steady_state_voltage_v,
    upsample_steps,
)

H = 1e-4  # 10 kHz


@pytest.fixture(scope="module")
def supply():
    return load_robot("irb6640").supply


def _reference(supply, load_w, v_start, sub=100):
    """Explicit Euler in the capacitor energy at h/sub, with instant chopper switching."""
    c, v0, r_s, r_b = (
        supply.dc_link_capacitance_f,
        supply.dc_link_no_load_voltage_v,
        supply.dc_link_source_resistance_ohm,
        supply.bleeder_resistance_ohm,
    )
    hh = H / sub
    v, on = v_start, False
    out, e_rect, e_bleed = [v], 0.0, 0.0
    for p in load_w:
        for _ in range(sub):
            if on and v <= supply.bleeder_off_voltage_v:
                on = False
            if not on and v >= supply.bleeder_on_voltage_v:
                on = True
            p_rect = v * (v0 - v) / r_s if v < v0 else 0.0
            p_bleed = v * v / r_b if on else 0.0
            e_rect += hh * p_rect
            e_bleed += hh * p_bleed
            v = np.sqrt(v * v + 2.0 * hh * (p_rect - p - p_bleed) / c)
        out.append(v)
    return np.array(out), e_rect, e_bleed


def test_matches_fine_step_reference_without_bleeder(supply):
    t = H * np.arange(3000)
    load = 3000.0 * np.sin(2 * np.pi * 3.0 * t) + 1500.0  # motoring and regenerating
    v, rect, bleed, _on = integrate_dc_link(supply, H, load)
    v_ref, e_rect_ref, _ = _reference(supply, load, v[0])
    # exact per-step solution vs 1 µs Euler: only the reference's O(h/100) error remains
    np.testing.assert_allclose(v, v_ref, atol=0.01)
    assert abs(rect.sum() * H - e_rect_ref) < 1e-3 * e_rect_ref
    assert v.max() > supply.dc_link_no_load_voltage_v  # the diodes did block


def test_bleeder_energy_matches_reference(supply):
    t = H * np.arange(3000)
    load = -6000.0 * np.ones_like(t)  # a long regeneration: the chopper cycles
    load[:300] = 500.0
    v, rect, bleed, on = integrate_dc_link(supply, H, load)
    _, _, e_bleed_ref = _reference(supply, load, v[0], sub=20)
    # switching is resolved to one 0.1 ms step against the reference's 5 µs: 3 % of the
    # bleeder energy (the chopper's timing quantisation, not a drift)
    assert abs(bleed.sum() * H - e_bleed_ref) < 0.03 * e_bleed_ref
    assert np.count_nonzero(np.diff(on.astype(int)) == 1) >= 3


def test_energy_balance_and_physical_bounds(supply, rng):
    t = np.arange(0.0, 4.0, 1e-3)
    axes = rng.normal(0, 4000, (t.size, 6)).cumsum(axis=0) * 0.02
    axes += 2500 * np.sin(2 * np.pi * 0.8 * t)[:, None]
    released = t > 0.5
    tr = simulate_supply(supply, t, axes, np.full(6, 15.0), released)
    e_rect = tr.energy_j(tr.rectifier_power_w)
    # the DC link: rectifier out = axes + bleeder + Δ½CV², to 0.1 % (it closes to rounding)
    assert abs(tr.energy_balance_residual_j()) < 1e-3 * e_rect
    # and independently of the model's own residual: the same balance from the trace's arrays
    e = tr.energy_j
    link = e(tr.axis_power_w) + e(tr.bleeder_power_w) + tr.stored_energy_change_j
    assert e_rect == pytest.approx(link, rel=1e-9, abs=1e-6)
    # the diode bridge never returns power to the grid
    assert tr.rectifier_power_w.min() >= -1e-9
    # voltage: not below the steady state of the largest load, not above the chopper's
    # on-voltage by more than one step of the largest regeneration
    load = tr.axis_power_w  # the cabinet and the brakes are not on the link
    v_floor = steady_state_voltage_v(supply, float(load.max()))
    overshoot = (
        -load.min() * tr.step_s / (supply.dc_link_capacitance_f * supply.bleeder_on_voltage_v)
    )
    assert tr.voltage_v.min() > v_floor - 1.0
    assert tr.voltage_v.max() <= supply.bleeder_on_voltage_v + overshoot + 1e-9
    # the AC side: the rectifier's output and the auxiliaries beside it, over the efficiency
    np.testing.assert_allclose(
        tr.ac_power_w * supply.rectifier_efficiency,
        tr.rectifier_power_w + tr.cabinet_power_w + tr.brake_power_w,
    )


def test_bleeder_hysteresis(supply):
    t = H * np.arange(20000)
    load = 4000.0 * np.sin(2 * np.pi * 1.0 * t) - 1500.0
    v, _rect, bleed, on = integrate_dc_link(supply, H, load)
    v_start = v[:-1]
    # off below its threshold: no bleeder power in a step that starts below the off-voltage
    assert np.all(bleed[v_start < supply.bleeder_off_voltage_v - 1e-9] == 0.0)
    assert np.all(bleed[on] > 0.0)
    switch_on = np.flatnonzero(np.diff(on.astype(int)) == 1) + 1
    switch_off = np.flatnonzero(np.diff(on.astype(int)) == -1) + 1
    assert switch_on.size >= 3 and switch_off.size >= 3
    # it switches on only after reaching the on-voltage, off only after falling to the off-voltage
    assert np.all(v_start[switch_on] >= supply.bleeder_on_voltage_v)
    assert np.all(v_start[switch_off] <= supply.bleeder_off_voltage_v)
    # hysteresis: between the thresholds the chopper is found both on and off
    band = (v_start > supply.bleeder_off_voltage_v + 1) & (
        v_start < supply.bleeder_on_voltage_v - 1
    )
    assert np.any(on[band]) and np.any(~on[band])


def test_voltage_sag_under_load(supply):
    assert steady_state_voltage_v(supply, 0.0) == supply.dc_link_no_load_voltage_v
    v = steady_state_voltage_v(supply, 10_000.0)
    # IRB6640.md: 565 V no load, about 540 V under load
    assert 530.0 < v < 550.0
    # the Thevenin identity V·(V0 − V)/R = P
    assert (
        abs(
            v * (supply.dc_link_no_load_voltage_v - v) / supply.dc_link_source_resistance_ohm
            - 10_000.0
        )
        < 1e-6
    )
    with pytest.raises(DcLinkError, match="exceeds"):
        steady_state_voltage_v(supply, 1e6)


def test_collapse_raises(supply):
    with pytest.raises(DcLinkError, match="undervoltage"):
        integrate_dc_link(supply, H, np.full(2000, 80_000.0), initial_voltage_v=560.0)


def test_upsampling_keeps_the_trapezoid_energy(rng):
    t = np.arange(0.0, 1.0, 1e-3)
    p = rng.normal(size=t.size) * 1000
    up = upsample_steps(t, p, 10)
    assert up.shape == (10 * (t.size - 1),)
    assert abs(up.sum() * 1e-4 - np.trapezoid(p, t)) < 1e-9


def test_brake_release_mask(supply):
    t = np.arange(0.0, 4.0, 1e-3)
    moving = ((t >= 0.5) & (t < 1.0)) | ((t >= 1.3) & (t < 1.6))
    # brakes at every stop after 50 ms: engaged before the first move (the run's start counts
    # as a stop), in the 0.3 s gap (released again 100 ms before the next move) and after
    # the last one
    released = brake_release_mask(t, moving, supply, engage_after_s=0.05)
    assert np.all(released[t < 0.05 - 2e-3]) and not np.any(released[(t > 0.052) & (t < 0.39)])
    first, last = t[released & (t > 0.1)][0], t[released][-1]
    assert abs(first - (0.5 - supply.brake_release_time_s)) < 1.5e-3
    assert abs(last - (t[moving][-1] + 0.05)) < 1.5e-3
    gap = (t > 1.0 + 0.05 + 2e-3) & (t < 1.3 - supply.brake_release_time_s - 2e-3)
    assert not np.any(released[gap])
    assert np.all(released[(t > 1.3 - supply.brake_release_time_s + 2e-3) & (t < 1.3)])
    assert not np.any(brake_release_mask(t, np.zeros_like(moving), supply, 0.05)[60:])
    # brakes after 1 s: the servo holds through the 0.3 s gap and the first 1 s of the
    # standstills at either end, then the brakes engage
    held = brake_release_mask(t, moving, supply, engage_after_s=1.0)
    assert np.all(held[(t >= 0.0) & (t < 1.6 + 1.0 - 2e-3)])
    assert not np.any(held[t > 1.6 + 1.0 + 2e-3])
    assert np.all(brake_release_mask(t, moving, supply, np.inf))
    assert np.all(held[moving]) and np.all(released[moving])


def test_regeneration_is_reused_by_the_other_axes(supply):
    t = np.arange(0.0, 0.5, 1e-3)
    axes = np.zeros((t.size, 6))
    axes[:, 0] = 3000.0  # motoring
    axes[:, 1] = -2000.0  # braking at the same time
    tr = simulate_supply(supply, t, axes, np.full(6, 15.0), np.ones(t.size, dtype=bool))
    # the bridge only makes up the difference, 1 kW net; the grid also feeds the cabinet and
    # the 90 W of brakes beside it
    np.testing.assert_allclose(tr.rectifier_power_w, 1000.0, rtol=1e-4)
    np.testing.assert_allclose(
        tr.ac_power_w * supply.rectifier_efficiency,
        1000.0 + supply.cabinet_power_w + 90.0,
        rtol=1e-4,
    )
    assert tr.energy_j(tr.bleeder_power_w) == 0.0


def test_regeneration_does_not_feed_the_auxiliaries(supply):
    """The cabinet and the brakes are fed from the AC input (robots.chain.supply): a braking
    axis with nothing else moving charges the capacitor to the chopper and the bleeder burns
    the rest, while the grid keeps feeding the auxiliaries."""
    t = np.arange(0.0, 2.0, 1e-3)
    axes = np.zeros((t.size, 6))
    # a long regenerating stretch at twice what the cabinet and the brakes draw: on the link
    # they would have taken half of it, fed from the AC input they take none
    axes[:, 1] = -2.0 * (supply.cabinet_power_w + 90.0)
    tr = simulate_supply(supply, t, axes, np.full(6, 15.0), np.ones(t.size, dtype=bool))
    e = tr.energy_j
    regen = -e(tr.axis_power_w)
    # the link: what the axis returns is stored (V0 → about the chopper's band) or burnt
    stored_max = (
        0.5
        * supply.dc_link_capacitance_f
        * (supply.bleeder_on_voltage_v**2 - supply.dc_link_no_load_voltage_v**2)
    )
    assert e(tr.bleeder_power_w) + tr.stored_energy_change_j == pytest.approx(
        regen + e(tr.rectifier_power_w), rel=1e-6
    )
    assert tr.stored_energy_change_j <= stored_max + 1e-6
    assert e(tr.bleeder_power_w) > regen - stored_max - 1.0  # 1 J: the rectifier's first steps
    # the grid still feeds the auxiliaries at their full power throughout
    aux = supply.cabinet_power_w + 90.0
    assert np.all(tr.ac_power_w * supply.rectifier_efficiency >= aux * (1 - 1e-9))


def test_rectifier_energy_from_the_bridge_current(supply, rng):
    """Independent of the energy balance the integrator is built on: while the diodes conduct,
    the bridge delivers (V0 − V)/R_s · V (its current into the link times the link voltage).
    Summed with the step's midpoint voltage it must equal the rectifier energy the model
    reports; 1e-4 relative leaves room for the midpoint rule over 0.1 ms steps (measured
    4e-6), far below any modelling error it would reveal (a wrong R_s or V0 moves it by %)."""
    n = 20000
    t = H * np.arange(n)
    # motoring and regenerating phases: the diodes conduct, then block while the link charges
    load = 1500 + 5000 * np.sin(2 * np.pi * 1.3 * t) + rng.normal(0, 300, n).cumsum() * 0.05
    v, rect, _bleed, _on = integrate_dc_link(supply, H, load)
    v_mid = 0.5 * (v[:-1] + v[1:])
    conducting = rect > 0.0
    assert 0.2 < conducting.mean() < 1.0  # both regimes occur: the check is not vacuous
    p_bridge = (
        (supply.dc_link_no_load_voltage_v - v_mid) / supply.dc_link_source_resistance_ohm * v_mid
    )
    e_bridge = float(np.sum(p_bridge[conducting]) * H)
    e_rect = float(np.sum(rect) * H)
    assert abs(e_bridge - e_rect) < 1e-4 * e_rect
