"""The cabinet's AC side: rectifier, DC-link capacitor, bleeder, electronics and brakes.

This module owns :class:`SupplyParameters` (loaded from a robot's ``supply.toml``) and the
DC-link model that turns the axes' DC-side power into the power drawn from the grid.

Topology: the diode bridge feeds the DC link, which carries the axes' inverters, the
capacitor and the bleeder. The controller electronics and the brake coils (the
*auxiliaries*) are fed from the AC input in parallel with the bridge, through the
controller's own low-voltage supply, not from the DC link: an IRC5 keeps running with its
drive bus switched off (the CTU-IIG Škoda cell's "bus-power-off" mode draws 172 W,
``../shared/external/ctu/SkodaRoboticCell-PowerSavingModes.xml``; IRB6640.md: bus power off
153–195 W), and the UR's ``cabinet_power`` is by its own definition the control box with the
arm unpowered. The brakes are released by the controller's 24 V supply (the IRC5's power
supply unit has a brake output; estimated from the product's layout, no shared source). So
regenerated energy that the other axes do not take stays in the capacitor or is burnt in
the bleeder; it cannot feed the electronics. The auxiliaries' path is given the bridge's
efficiency (estimated: ``cabinet_power`` was estimated from input-side standstill figures
with it, so every standstill input power is what it was when the auxiliaries sat on the DC
link).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
from scipy.signal import lfilter

from robots.datafile import load_dataclass, parameter
from robots.errors import ParameterFileError, RobotsError


@dataclass(frozen=True)
class SupplyParameters:
    """Supply data of one robot's cabinet.

    Attributes:
        grid_voltage_v: line-to-line rms voltage of the three-phase supply [V].
        grid_frequency_hz: supply frequency [Hz].
        rectifier_efficiency: diode bridge efficiency, P_dc / P_ac [1].
        dc_link_no_load_voltage_v: DC-link voltage with no load, √2·U_LL [V].
        dc_link_source_resistance_ohm: DC-equivalent source resistance of bridge and line,
            which sets the voltage sag under load [Ω].
        dc_link_capacitance_f: total DC-link capacitance C [F].
        bleeder_on_voltage_v: chopper switches on above this voltage [V].
        bleeder_off_voltage_v: chopper switches off below this voltage [V].
        bleeder_resistance_ohm: brake resistor [Ω].
        bleeder_continuous_power_w: resistor's continuous rating [W].
        cabinet_power_w: controller electronics with motors off, brakes on [W].
        brake_release_time_s: brakes are released this long before motion starts [s]. When
            they engage during a cycle is the controller's setting, not the cabinet's
            (``robots.energy.rules.DatasetRules.brake_engage_after_s``).
        brake_engage_time_s: the brakes hold this long after they are told to engage [s];
            with the release time, the shortest standstill worth engaging them for.
        bus_off_power_w: controller electronics with the drive (DC bus) power off [W].
        bus_off_switch_time_s: shortest standstill that can switch the drive bus off and on
            again, switching included [s].
        sources: file key -> where the value came from.
    """

    grid_voltage_v: float = parameter("grid_voltage", "V")
    grid_frequency_hz: float = parameter("grid_frequency", "Hz")
    rectifier_efficiency: float = parameter("rectifier_efficiency", "1")
    dc_link_no_load_voltage_v: float = parameter("dc_link_no_load_voltage", "V")
    dc_link_source_resistance_ohm: float = parameter("dc_link_source_resistance", "ohm")
    dc_link_capacitance_f: float = parameter("dc_link_capacitance", "F")
    bleeder_on_voltage_v: float = parameter("bleeder_on_voltage", "V")
    bleeder_off_voltage_v: float = parameter("bleeder_off_voltage", "V")
    bleeder_resistance_ohm: float = parameter("bleeder_resistance", "ohm")
    bleeder_continuous_power_w: float = parameter("bleeder_continuous_power", "W")
    cabinet_power_w: float = parameter("cabinet_power", "W", sign="nonnegative")
    brake_release_time_s: float = parameter("brake_release_time", "s", sign="nonnegative")
    brake_engage_time_s: float = parameter("brake_engage_time", "s", sign="nonnegative")
    bus_off_power_w: float = parameter("bus_off_power", "W", sign="nonnegative")
    bus_off_switch_time_s: float = parameter("bus_off_switch_time", "s", sign="nonnegative")
    sources: dict[str, str]

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not np.isfinite(v):
                raise ParameterFileError(f"SupplyParameters.{f.name} is not finite: {v!r}")
        if not 0.0 < self.rectifier_efficiency <= 1.0:
            raise ParameterFileError(
                f"SupplyParameters.rectifier_efficiency must be in (0, 1], "
                f"got {self.rectifier_efficiency!r}"
            )
        if not (
            self.dc_link_no_load_voltage_v < self.bleeder_off_voltage_v < self.bleeder_on_voltage_v
        ):
            raise ParameterFileError(
                "SupplyParameters: need dc_link_no_load_voltage < bleeder_off_voltage < "
                f"bleeder_on_voltage, got {self.dc_link_no_load_voltage_v}, "
                f"{self.bleeder_off_voltage_v}, {self.bleeder_on_voltage_v} V"
            )

    @classmethod
    def from_file(cls, path: Path) -> SupplyParameters:
        """Load ``supply.toml``: one table per field, keyed as in the field's ``parameter``."""
        return load_dataclass(cls, path)


# --------------------------------------------------------------------------------------------
# The DC-link model: axis powers -> rectifier, capacitor, bleeder -> AC input power.
# --------------------------------------------------------------------------------------------

#: the DC link is integrated at this rate or faster [Hz]
DC_LINK_MIN_RATE_HZ = 10_000.0

#: below this fraction of the no-load voltage the drives trip on undervoltage (estimated:
#: typical servo-drive undervoltage trip around 70 % of the nominal DC-link voltage)
UNDERVOLTAGE_FRACTION = 0.7


class DcLinkError(RobotsError):
    """The DC link left its physical range (the supply cannot carry the load)."""


@dataclass(frozen=True)
class DcLinkTrace:
    """The DC link and the AC input, step by step at the DC-link rate.

    Step ``k`` covers [t_k, t_k + step_s); every power is the step's mean, so an energy is
    ``power.sum() * step_s`` exactly and the balances

        E_rectifier = E_axes + E_bleeder + ½·C·(V_end² − V_start²)          (DC link)
        η·E_ac = E_rectifier + E_cabinet + E_brakes                           (AC input)

    hold to rounding (:meth:`energy_balance_residual_j`): the cabinet electronics and the
    brakes are fed from the AC input beside the bridge (the module docstring).

    Attributes:
        t_s: step start times [s]. Shape (n_steps,).
        step_s: step length h [s].
        axis_power_w: net DC power of all axes (regeneration negative) [W]. Shape (n_steps,).
        cabinet_power_w: controller electronics, fed from the AC input [W]. Shape (n_steps,).
        brake_power_w: holding brakes while released, fed from the AC input [W].
            Shape (n_steps,).
        rectifier_power_w: DC power out of the diode bridge into the DC link, never
            negative [W].
        ac_power_w: three-phase input power, (rectifier + cabinet + brakes) / η [W].
            Shape (n_steps,).
        bleeder_power_w: power burnt in the brake resistor [W]. Shape (n_steps,).
        bleeder_on: chopper state during the step. Shape (n_steps,).
        voltage_v: DC-link voltage at the step boundaries [V]. Shape (n_steps + 1,).
        capacitance_f: the DC-link capacitance C [F].
    """

    t_s: np.ndarray
    step_s: float
    axis_power_w: np.ndarray
    cabinet_power_w: np.ndarray
    brake_power_w: np.ndarray
    rectifier_power_w: np.ndarray
    ac_power_w: np.ndarray
    bleeder_power_w: np.ndarray
    bleeder_on: np.ndarray
    voltage_v: np.ndarray
    capacitance_f: float

    @property
    def n_steps(self) -> int:
        return int(self.t_s.shape[0])

    def energy_j(self, power_w: np.ndarray) -> float:
        """∫ P dt of a step-wise power of this trace [J]."""
        return float(np.sum(power_w) * self.step_s)

    @property
    def stored_energy_change_j(self) -> float:
        """½·C·(V_end² − V_start²) [J]."""
        v0, v1 = float(self.voltage_v[0]), float(self.voltage_v[-1])
        return 0.5 * self.capacitance_f * (v1 * v1 - v0 * v0)

    def energy_balance_residual_j(self) -> float:
        """The DC link's balance: rectifier energy minus what the link feeds and stores [J]
        (zero up to rounding)."""
        e = self.energy_j
        return (
            e(self.rectifier_power_w)
            - e(self.axis_power_w)
            - e(self.bleeder_power_w)
            - self.stored_energy_change_j
        )


def steady_state_voltage_v(supply: SupplyParameters, load_power_w: float) -> float:
    """DC-link voltage with a constant load on the rectifier, V·(V0 − V)/R_s = P [V].

    The bridge with its line is a source V0 behind R_s (the DC equivalent of the commutation
    overlap, which makes the voltage sag under load); for P ≤ 0 the diodes block and the
    voltage stays at (or above) V0.
    """
    v0, r = supply.dc_link_no_load_voltage_v, supply.dc_link_source_resistance_ohm
    if load_power_w <= 0.0:
        return v0
    disc = v0 * v0 - 4.0 * r * load_power_w
    if disc < 0.0:
        raise DcLinkError(
            f"DC link: a load of {load_power_w:.0f} W exceeds the {v0 * v0 / (4 * r):.0f} W the "
            f"rectifier can deliver through {r} ohm"
        )
    return 0.5 * (v0 + np.sqrt(disc))


def integrate_dc_link(
    supply: SupplyParameters,
    step_s: float,
    load_power_w: np.ndarray,
    initial_voltage_v: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Integrate the DC-link capacitor, C·V·dV/dt = P_rect(V) − P_load − P_bleed(V).

    Three regimes, each integrated exactly for a load held constant over a step:

    * conducting (V ≤ V0): the bridge feeds a current (V0 − V)/R_s, so
      C·dV/dt = (V0 − V)/R_s − P/V, linear in V for a known load current P/V_mid, which is
      found by fixed-point iteration (it converges by the factor R_s·P/V² ≈ 0.05 per pass);
    * floating (V > V0, chopper off): the diodes block, d(½CV²)/dt = −P;
    * bleeding (chopper on): d(½CV²)/dt = −P − V²/R_b, linear in the stored energy.

    The chopper switches on when V reaches the on-voltage and off when it falls to the
    off-voltage (hysteresis). Each regime runs as a vectorised solve over a window of steps
    up to the first step that leaves it, so the cost grows with the number of regime changes,
    not the number of steps.

    Args:
        supply: the cabinet's supply data.
        step_s: step length h [s].
        load_power_w: everything the DC link feeds besides the bleeder: the axes' net
            power [W]. Shape (n_steps,).
        initial_voltage_v: V at t = 0; None: the steady state of the first step's load.

    Returns:
        (voltage_v (n_steps + 1,), rectifier_power_w, bleeder_power_w, bleeder_on), the
        last three of shape (n_steps,).

    Raises:
        DcLinkError: the voltage fell below the drives' undervoltage trip.
    """
    # One function of ~150 lines on purpose: the three regimes share the window state and
    # hand over to each other step by step; split apart they would pass a dozen locals around.
    p = np.ascontiguousarray(load_power_w, dtype=float)
    n = p.shape[0]
    c = supply.dc_link_capacitance_f
    v0 = supply.dc_link_no_load_voltage_v
    r_s = supply.dc_link_source_resistance_ohm
    h = float(step_s)
    e_nl = 0.5 * c * v0 * v0
    e_on = 0.5 * c * supply.bleeder_on_voltage_v**2
    e_off = 0.5 * c * supply.bleeder_off_voltage_v**2
    v_trip = UNDERVOLTAGE_FRACTION * v0
    a_c = np.exp(-h / (r_s * c))
    lam = 2.0 / (c * supply.bleeder_resistance_ohm)
    a_b = np.exp(-lam * h)
    b_c = np.array([1.0 - a_c])
    den_c = np.array([1.0, -a_c])
    b_b = np.array([-(1.0 - a_b) / lam])
    den_b = np.array([1.0, -a_b])

    voltage = np.empty(n + 1)
    rect_j = np.zeros(n)
    bleed_j = np.zeros(n)
    on = np.zeros(n, dtype=bool)
    if initial_voltage_v is None:
        initial_voltage_v = steady_state_voltage_v(supply, float(p[0]) if n else 0.0)
    voltage[0] = float(initial_voltage_v)
    regime = (
        "C" if voltage[0] <= v0 else ("B" if voltage[0] >= supply.bleeder_on_voltage_v else "F")
    )
    window = {"C": 4096, "F": 256, "B": 256}
    c_reach = max(64, int(np.ceil(10.0 * r_s * c / h)))  # ten time constants R_s·C
    tol_v = 1e-5 * v0  # 5.7 mV: the load current P/V to 1e-5 of itself
    i = 0
    while i < n:
        w = min(window[regime], n - i)
        seg = p[i : i + w]
        vk = voltage[i]
        if regime == "C":
            # V can only rise above V0 after the load turns negative (regeneration beats the
            # other loads); a few time constants after that is as far as this window must go
            negative = seg < 0.0
            if np.any(negative):
                w = min(w, int(np.argmax(negative)) + c_reach)
                seg = seg[:w]
            # first-order quasi-static guess of the mid-step voltage, V ≈ V0 − R_s·P/V0, then
            # fixed-point on the load current I = P / V_mid
            rp = r_s * seg
            rp_max = float(np.max(np.abs(rp)))
            vmid = v0 - rp * (1.0 / v0)
            if rp_max > 0.25 * v0 * v0:  # beyond the bridge's maximum power: keep V_mid > 0
                np.maximum(vmid, 0.5 * v0, out=vmid)
            vmid[0] = vk
            zi = np.array([a_c * vk])
            vprev = np.empty(w)
            vprev[0] = vk
            passes, m = 1, 0
            while m < passes:
                vn, _zf = lfilter(b_c, den_c, v0 - rp / vmid, zi=zi)
                vprev[1:] = vn[:-1]
                new_mid = 0.5 * (vprev + vn)
                if m == 0:
                    # the map V_mid -> V_mid contracts by κ = R_s·|P|/V², so after m passes
                    # the error is about κ^m times the first pass's change: stop below
                    # tol_v
                    change = float(np.max(np.abs(new_mid - vmid)))
                    kappa = min(rp_max / float(np.min(new_mid)) ** 2, 0.5)
                    if change > tol_v and kappa > 0.0:
                        passes = min(
                            12, max(2, int(np.ceil(np.log(tol_v / change) / np.log(kappa))))
                        )
                    elif change > tol_v:
                        passes = 2
                vmid = new_mid
                m += 1
            exceed = vn > v0
            length = int(np.argmax(exceed)) if np.any(exceed) else w
            low = ~(vn[: max(length, 1)] >= v_trip)  # NaN counts as collapsed
            if np.any(low):
                k = int(np.argmax(low))
                raise DcLinkError(
                    f"DC link: voltage fell below the {v_trip:.0f} V undervoltage trip at step "
                    f"{i + k} (t = {(i + k) * h:.4f} s) under a load of {seg[k]:.0f} W; the "
                    f"rectifier delivers at most {v0 * v0 / (4 * r_s):.0f} W"
                )
            if length:
                voltage[i + 1 : i + length + 1] = vn[:length]
                # ½C·(V_{k+1}² − V_k²) = C·(V_{k+1} − V_k)·V_mid, plus what the load took
                rect_j[i : i + length] = (
                    c * (vn[:length] - vprev[:length]) * new_mid[:length] + seg[:length] * h
                )
            nxt = "F" if length < w else "C"
        elif regime == "F":
            en = 0.5 * c * vk * vk - h * np.cumsum(seg)
            leave = (en < e_nl) | (en >= e_on)
            length = int(np.argmax(leave)) + 1 if np.any(leave) else w
            voltage[i + 1 : i + length + 1] = np.sqrt(2.0 * np.maximum(en[:length], 0.0) / c)
            if length < w or leave[-1]:
                nxt = "C" if en[length - 1] < e_nl else "B"
            else:
                nxt = "F"
        else:  # "B"
            ek = 0.5 * c * vk * vk
            en, _zf = lfilter(b_b, den_b, seg, zi=np.array([a_b * ek]))
            leave = en <= e_off
            length = int(np.argmax(leave)) + 1 if np.any(leave) else w
            eprev = np.empty(length)
            eprev[0] = ek
            eprev[1:] = en[: length - 1]
            bleed_j[i : i + length] = eprev - en[:length] - seg[:length] * h
            on[i : i + length] = True
            voltage[i + 1 : i + length + 1] = np.sqrt(2.0 * en[:length] / c)
            nxt = "F" if (length < w or leave[-1]) else "B"
        if nxt == regime:
            window[regime] = min(2 * window[regime], 16384)
        else:
            window[regime] = min(max(2 * length, 32), 16384)
        i += length
        regime = nxt
    return voltage, rect_j / h, bleed_j / h, on


def brake_release_mask(
    t_s: np.ndarray, in_motion: np.ndarray, supply: SupplyParameters, engage_after_s: float
) -> np.ndarray:
    """Where the holding brakes are released. Shape (n_samples,).

    The servo holds the arm through every standstill shorter than ``engage_after_s``; in a
    longer one the brakes engage ``engage_after_s`` after the stop and are released again
    ``brake_release_time`` before the next motion. A standstill at the start of the run
    counts from the run's first sample, one at its end lasts to the last sample.

    Args:
        t_s: sample times [s]. Shape (n_samples,).
        in_motion: True where any joint moves. Shape (n_samples,).
        supply: the brakes' release time.
        engage_after_s: standstill time after which the brakes engage [s]; 0: at once,
            ``inf``: never (the servo holds throughout).
    """
    t = np.asarray(t_s, dtype=float)
    moving = np.asarray(in_motion, dtype=bool)
    n = t.shape[0]
    if not np.isfinite(engage_after_s):
        return np.ones(n, dtype=bool)
    idx = np.flatnonzero(moving)
    # the standstills: before the first motion, between motions, after the last one
    if idx.size:
        starts = idx[np.r_[True, np.diff(idx) > 1]]
        ends = idx[np.r_[np.diff(idx) > 1, True]]
        stop_t = np.r_[t[0], t[ends]]
        next_start_t = np.r_[t[starts], np.inf]
    else:
        stop_t, next_start_t = np.array([t[0]]), np.array([np.inf])
    # engaged on [stop + engage_after, next start − release) where that is not empty
    eps = 1e-12
    lo = np.searchsorted(t, stop_t + engage_after_s - eps, side="left")
    hi = np.searchsorted(t, next_start_t - supply.brake_release_time_s - eps, side="left")
    keep = hi > lo
    delta = np.zeros(n + 1, dtype=int)
    np.add.at(delta, lo[keep], 1)
    np.add.at(delta, hi[keep], -1)
    engaged = np.cumsum(delta[:-1]) > 0
    return ~engaged | moving


def upsample_steps(t_s: np.ndarray, values: np.ndarray, steps_per_sample: int) -> np.ndarray:
    """Step means of the piecewise-linear interpolant of samples, at ``steps_per_sample``
    steps between consecutive samples.

    The mean of a linear segment over a sub-step is its value at the sub-step's midpoint, so
    the step sum times the step length equals the trapezoidal integral of the samples
    exactly: upsampling adds no energy and loses none.

    Args:
        t_s: sample times, uniformly spaced [s]. Shape (n_samples,).
        values: shape (n_samples,) or (n_samples, m).
        steps_per_sample: sub-steps per sample interval (≥ 1).

    Returns:
        shape ((n_samples − 1)·steps_per_sample,) or (..., m).
    """
    v = np.asarray(values, dtype=float)
    frac = (np.arange(steps_per_sample) + 0.5) / steps_per_sample
    left, right = v[:-1], v[1:]
    if v.ndim == 1:
        out = left[:, None] + (right - left)[:, None] * frac[None, :]
        return out.reshape(-1)
    out = left[:, None, :] + (right - left)[:, None, :] * frac[None, :, None]
    return out.reshape(-1, v.shape[1])


def simulate_supply(
    supply: SupplyParameters,
    t_s: np.ndarray,
    axis_power_w: np.ndarray,
    brake_power_w: np.ndarray,
    brakes_released: np.ndarray,
    *,
    rate_hz: float = DC_LINK_MIN_RATE_HZ,
    initial_voltage_v: float | None = None,
) -> DcLinkTrace:
    """The cabinet's supply along a run: DC link at ≥ ``rate_hz`` and the AC input power.

    The axis powers arrive at the trajectory rate; they are upsampled by
    :func:`upsample_steps` (linear interpolation, energy-exact), and so is the brakes' power.
    The axes load the DC link; the cabinet electronics and the released brakes are
    constant-power loads on the AC input beside the bridge (the module docstring). The
    bridge never returns power: P_ac = (P_rect + P_cabinet + P_brakes) / η.

    Args:
        supply: the supply data.
        t_s: trajectory sample times, uniform [s]. Shape (n_samples,).
        axis_power_w: DC-side power per axis (:class:`robots.chain.drive.DrivePower`) [W].
            Shape (n_samples, n_joints).
        brake_power_w: holding-brake power per axis while released [W]. Shape (n_joints,).
        brakes_released: per sample. Shape (n_samples,).
        rate_hz: minimum DC-link rate; the actual rate is the next whole multiple of the
            trajectory rate.
        initial_voltage_v: V at the start; None: the steady state of the first load.
    """
    t = np.asarray(t_s, dtype=float)
    dt = float(t[1] - t[0])
    sub = max(1, int(np.ceil(rate_hz * dt - 1e-9)))
    h = dt / sub
    p_axes = np.asarray(axis_power_w, dtype=float)
    axes = upsample_steps(t, p_axes @ np.ones(p_axes.shape[1]), sub)
    n_steps = axes.shape[0]
    step_t = t[0] + h * np.arange(n_steps)
    # the brakes' power, like the axes', is interpolated linearly between samples: a
    # release or engagement ramps over one sample interval, and its energy is the trapezoid
    brake_samples = np.where(
        np.asarray(brakes_released, dtype=bool), float(np.sum(brake_power_w)), 0.0
    )
    # piecewise constant: each interval's mean (the trapezoid) held over its sub-steps
    brakes = np.repeat(0.5 * (brake_samples[:-1] + brake_samples[1:]), sub)
    cabinet = np.full(n_steps, supply.cabinet_power_w)
    voltage, rect, bleed, on = integrate_dc_link(
        supply, h, axes, initial_voltage_v=initial_voltage_v
    )
    return DcLinkTrace(
        t_s=step_t,
        step_s=h,
        axis_power_w=axes,
        cabinet_power_w=cabinet,
        brake_power_w=brakes,
        rectifier_power_w=rect,
        ac_power_w=(rect + cabinet + brakes) / supply.rectifier_efficiency,
        bleeder_power_w=bleed,
        bleeder_on=on,
        voltage_v=voltage,
        capacitance_f=supply.dc_link_capacitance_f,
    )
