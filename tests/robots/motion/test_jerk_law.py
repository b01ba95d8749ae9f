"""The grid time law of linear paths (robots/motion/jerk_law.py) and its realisation."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import quad

import robots.motion.grid_lp as grid_lp
import robots.motion.jerk_law as jerk_law
import robots.motion.time_law as time_law
import robots.motion.topp as topp
from robots.errors import MotionFallbackWarning
from robots.model.dynamic_limits import TORQUE_MARGIN
from robots.model.dynamics import inverse_dynamics
from robots.model.kinematics import solve_ik
from robots.motion import frame_matrix, plan_instructions
from robots.motion.frames import robtarget_at
from robots.motion.load import loaded_robot
from robots.motion.pieces import PathPiece
from robots.motion.topp import torque_line_time_bound_s
from robots.rapid.program import MoveInstruction, SourceRef
from tests.rapid_programs import FINE, GUN, robtarget, speed, spot_gun, zone

Q_A = np.radians([0.0, 10.0, -20.0, 0.0, 40.0, 0.0])
Q_B = np.radians([30.0, 20.0, -10.0, 20.0, 50.0, -30.0])
Q_C = np.radians([40.0, 5.0, -30.0, 10.0, 60.0, -20.0])


def movel(kin, q, v, z=FINE, line=1, tool=GUN, target=None):
    return MoveInstruction(
        "MoveL",
        robtarget_at(kin, q, tool, f"p{line}") if target is None else target,
        speed(v),
        z,
        tool,
        None,
        None,
        None,
        SourceRef("test.mod", line, 5),
    )


def planned_laws(monkeypatch, robot, instructions, start_q=Q_A):
    """Plan ``instructions`` from rest at ``start_q``; the grid laws the planner made, with
    the path, spline, derivatives and limits each was made for."""
    seen = []
    real = time_law.grid_law

    def spy(path, spline, derivs, lim, *args):
        law = real(path, spline, derivs, lim, *args)
        seen.append((path, spline, derivs, lim, law))
        return law

    monkeypatch.setattr(time_law, "grid_law", spy)
    traj = plan_instructions(instructions, robot, start_q)
    return traj, seen


def dense_ratio(robot, path, spline, derivs, lim, law, rate_hz=20_000.0):
    """Largest share of a limit on a uniform grid at ``rate_hz`` (independent of the law's
    own check samples), as the time stretch it would need: max(q̇/v, √(q̈/a), ∛(q⃛/j),
    √(torque / bound), ṡ / TCP limit). The torque is the nominal inverse dynamics, not the
    path coefficients the law used."""
    t = np.linspace(0.0, law.duration_s, int(law.duration_s * rate_hz) + 1)
    q, qd, qdd, qddd = PathPiece(spline, derivs, law, law.duration_s).evaluate(t)
    s, sd, _, _ = law.evaluate(t)
    tau = inverse_dynamics(robot, q, qd, qdd).total_nm
    r_t = np.max(np.abs(tau) / (TORQUE_MARGIN * robot.limits.max_torque_nm))
    return max(
        float(np.max(np.abs(qd) / lim.max_velocity_rad_s)),
        math.sqrt(float(np.max(np.abs(qdd) / lim.max_acceleration_rad_s2))),
        float(np.cbrt(np.max(np.abs(qddd) / lim.max_jerk_rad_s3))),
        math.sqrt(float(r_t)),
        float(np.max(sd / path.speed_limit(s))),
    )


def test_realisation_meets_the_nodes_and_integrates(monkeypatch, robot, kin):
    # Each interval's quintic passes through its nodes' (s, ṡ, s̈), and ṡ, s̈, s⃛ are the
    # derivatives of s, ṡ, s̈: trapezoidal integrals at 20 kHz agree to dt²/12·max|next| ·
    # duration (< 1e-7 here) for s and ṡ; the jerk may step at a node, where the rule errs
    # by |step|·dt/2, so s̈ is allowed the sum of those (+1e-6). A wrong coefficient would be
    # off by a sizeable part of the path, its speed or its acceleration.
    _, seen = planned_laws(monkeypatch, robot, [movel(kin, Q_B, 1.0)])
    law = seen[-1][-1]
    s, sd, sdd, _ = law.evaluate(law.t_nodes)
    np.testing.assert_allclose(s, law.s_nodes, atol=1e-9)
    np.testing.assert_allclose(sd, law.sd_nodes, atol=1e-9)
    np.testing.assert_allclose(sdd, law.sdd_nodes, atol=1e-7)
    t = np.linspace(0.0, law.duration_s, int(law.duration_s * 20_000) + 1)
    vals = law.evaluate(t)
    dt = t[1] - t[0]
    steps = float(np.sum(np.abs(np.diff(vals[3])))) * dt / 2
    for lower, higher, tol in ((0, 1, 1e-7), (1, 2, 1e-6), (2, 3, steps + 1e-6)):
        trapezoids = 0.5 * (vals[higher][1:] + vals[higher][:-1]) * dt
        integral = np.concatenate([[0.0], np.cumsum(trapezoids)])
        assert np.max(np.abs(vals[lower][0] + integral - vals[lower])) < tol
    # s never runs backwards and ends at rest at the path's end
    assert np.all(np.diff(vals[0]) >= -1e-12) and abs(vals[0][-1] - law.length) < 1e-9


@pytest.mark.parametrize("from_rest", [True, False])
def test_realised_times_are_the_integral_of_ds_over_speed(rng, from_rest):
    # _realise's interval durations against scipy's adaptive quadrature of ∫ds/√x(s) with
    # x(s) = x_i + 2u_i·σ + (u_{i+1} − u_i)/Δ_i·σ² (its own Gauss-Legendre rule, 8 points:
    # on x bounded away from 0 it errs by < 1e-12 relative; 1e-10 allows that and quad's
    # 1e-13), and the pure jerk phases at the ends, 3Δ/ṡ at the inner node
    n = 50
    dl = rng.uniform(2e-3, 1e-2, n)
    s = np.concatenate([[0.0], np.cumsum(dl)])
    x = rng.uniform(0.5, 2.0, n + 1)
    x[-1] = 0.0
    if from_rest:
        x[0] = 0.0
    # u with x_{i+1} − x_i = Δ_i(u_i + u_{i+1}) is not needed for ∫ds/ṡ: any u keeps x > 0
    u = rng.uniform(-2.0, 2.0, n + 1)
    prof = jerk_law._realise(s, dl, x, u, from_rest)
    h = np.diff(prof.t_nodes)
    first, checked = (1 if from_rest else 0), 0
    for i in range(first, n - 1):
        slope = (u[i + 1] - u[i]) / dl[i]

        def speed(sig, i=i, slope=slope):
            return math.sqrt(x[i] + 2.0 * u[i] * sig + slope * sig * sig)

        if min(x[i] + 2.0 * u[i] * g + slope * g * g for g in np.linspace(0.0, dl[i], 50)) < 0.2:
            continue  # x near 0 inside: the 8-point rule's error grows there (not this test)
        want = quad(lambda sig: 1.0 / speed(sig), 0.0, dl[i], epsabs=0.0, epsrel=1e-13)[0]
        assert h[i] == pytest.approx(want, rel=1e-10), i
        checked += 1
    assert checked > 25  # most intervals keep x well above 0
    assert h[-1] == pytest.approx(3.0 * dl[-1] / math.sqrt(x[-2]), rel=1e-15)
    if from_rest:
        assert h[0] == pytest.approx(3.0 * dl[0] / math.sqrt(x[1]), rel=1e-15)
    # a speed that vanishes inside the path: no law
    x_stop = x.copy()
    x_stop[n // 2] = 0.0
    u_stop = np.zeros(n + 1)
    assert jerk_law._realise(s, dl, x_stop, u_stop, from_rest) is None


@pytest.mark.parametrize("v_tcp", [1.0, 2.0])
def test_grid_law_beats_constant_limits_per_section(monkeypatch, robot, kin, v_tcp):
    # Both laws keep the same limits (each checked on its own dense samples); limits that vary
    # along the line are faster where the line's fast part is long (measured: 1.33 vs 1.42 s
    # at v1000, 0.90 vs 1.06 s at v2000), and neither beats the jerk-free TOPP-RA bound
    # (0.5 %: its discretisation).
    target = robtarget_at(kin, Q_B, GUN, "pB")
    _, seen = planned_laws(monkeypatch, robot, [movel(kin, Q_B, v_tcp)])
    path, spline, derivs, lim, law = seen[-1]
    sections = time_law.section_time_law(
        kin, path, spline, derivs, lim, "t", time_law.topp_law(path, spline, derivs, lim)
    )
    bound = torque_line_time_bound_s(
        kin,
        robot,
        Q_A,
        frame_matrix(target.frame),
        frame_matrix(GUN.tframe),
        v_tcp,
        math.radians(500.0),
    )
    assert bound * (1 - 5e-3) <= law.duration_s < 0.97 * sections.duration_s


def test_fallback_to_the_section_law_is_counted(monkeypatch, robot, kin):
    # Where the grid law finds no law (here: forced), the group is timed by the section law,
    # and the count says so; the plan is the section law's.
    monkeypatch.setattr(time_law, "grid_law", lambda *args: None)
    before = time_law.LAWS_USED["sections"]
    ins = [movel(kin, Q_B, 1.0, zone(50)), movel(kin, Q_C, 0.5, line=2)]
    with pytest.warns(MotionFallbackWarning, match=r"test.mod:1:.*timed by the section law"):
        traj = plan_instructions(ins, robot, Q_A)
    assert time_law.LAWS_USED["sections"] == before + 1
    assert traj.duration_s > 0.0


#: Station A's gun (scripts/make_station_a.py: TCP 450 mm ahead and 350 mm out of the
#: flange, 150 kg with its centre of mass 300 mm ahead of the flange).
STATION_GUN = spot_gun((0.45, 0.0, 0.35), (0.3, 0.0, 0.0))
#: R1's spot point pR1_G2_W1 of Station A (at joints [35, 45, -20, 25, 55, 40] deg), and the
#: route that backs the gun out of it by 0.55 m along its electrode axis (R), crosses by the
#: midpoint V of R and A, and enters R1's next opening pR1_G4_W1 along its axis from 0.55 m
#: (A), every MoveL at v2500, z100 except the last (fine); base frame, m and (w, x, y, z).
#: The lines R-V and V-A are 0.199 m long: the z100 zones touch. Found by
#: scripts/search_grid_collapse.py ("pR1_G2_W1->pR1_G4_W1 back/cross/enter", one of 85
#: fallbacks among R1's ~500 routes, all with touching corners): the IK knots of two touching
#: corners had the shared end point twice, 1.1e-16 m apart, the joint spline rang there
#: (q‴ ~ 4e7 rad/m³), every jerk pass set x = 0 at an interior node, and the section law
#: gave 10.373 s (with these rounded coordinates it raised "path section too curved").
Q_SPOT = np.radians([35.0, 45.0, -20.0, 25.0, 55.0, 40.0])
_OUT = (0.046600993, -0.150539978, -0.966934857, -0.200506970)
_IN = (0.029522008, -0.136128035, -0.978864255, -0.149741039)
ROUTE = (
    ((1.374583391, 1.384538260, 1.306277833), _OUT, zone(100)),
    ((1.435674442, 1.200066922, 1.265732256), _OUT, zone(100)),
    ((1.496765493, 1.015595584, 1.225186680), _IN, zone(100)),
    ((1.487400000, 1.181250000, 0.700810000), _IN, FINE),
)


def topp_reference_s(monkeypatch, path, spline, derivs, lim) -> float:
    """TOPP-RA's time-optimal duration of the same path without a jerk limit [s], under the
    whole joint acceleration limits and the whole path torque bound (the grid law keeps 97 %
    and 99 % of them at its nodes): a jerk-limited law under the same limits cannot be
    faster, up to TOPP-RA's discretisation. Constant s̈ per grid interval: Δt = 2Δs/(ṡ₀+ṡ₁)."""
    monkeypatch.setattr(topp, "TOPP_ACCELERATION_SHARE", 1.0)
    law = topp.topp_law(path, spline, derivs, lim)
    return float(np.sum(2.0 * np.diff(law.grid) / (law.sd[1:] + law.sd[:-1])))


def test_route_with_touching_corners_gets_a_grid_law(monkeypatch, robot, kin):
    # The back-out / cross / enter route: the grid law (not the section law: no warning, the
    # count of "grid" grows by this one linear group) keeps every joint's velocity,
    # acceleration and jerk, the torque bound and the TCP limit on an independent 20 kHz grid
    # (0.5 %: the path torque coefficients' interpolation between IK knots, as above), and
    # its duration lies between TOPP-RA's jerk-free optimum of the same path (0.5 %: its
    # discretisation) and 1.5x it (measured: 1.556 s against 1.103 s, 1.41x: three corners
    # and the 0.15 s jerk ramps at v2500; the single v2000 line above is at 1.25x).
    ins = [
        movel(kin, None, 2.5, z, line=k + 1, tool=STATION_GUN, target=robtarget(p, q, f"p{k}"))
        for k, (p, q, z) in enumerate(ROUTE)
    ]
    before = time_law.LAWS_USED.copy()
    with warnings.catch_warnings():
        warnings.simplefilter("error", MotionFallbackWarning)
        traj, seen = planned_laws(monkeypatch, robot, ins, Q_SPOT)
    assert time_law.LAWS_USED["grid"] == before["grid"] + 1
    assert time_law.LAWS_USED["sections"] == before["sections"]
    path, spline, derivs, lim, law = seen[-1]
    assert len(path.radii) == 3 and law is not None
    assert traj.duration_s == pytest.approx(law.duration_s, abs=1e-3)  # sampled at 1 kHz
    loaded = loaded_robot(robot, ins)
    assert dense_ratio(loaded, path, spline, derivs, lim, law) <= 1.0 + 5e-3
    reference = topp_reference_s(monkeypatch, path, spline, derivs, lim)
    assert reference * (1 - 5e-3) <= law.duration_s <= 1.5 * reference


@pytest.mark.parametrize("v_tcp", [0.5, 2.0])
def test_outer_retry_alone_keeps_the_limits_and_the_time(monkeypatch, robot, kin, v_tcp):
    # The retry's passes on a path where the first-order passes succeed (forced here to find
    # nothing): the law keeps every limit on the independent 20 kHz grid (0.5 %, as above),
    # and its duration is that of the first-order law (0.1 %; measured: equal to 1e-10 at
    # both speeds, 2.332 and 0.900 s: the outer objective's first tangent is the first-order
    # objective at σ, and both LPs end on the same vertex here), so the retry is no slower
    # where it is not needed.
    _, seen = planned_laws(monkeypatch, robot, [movel(kin, Q_B, v_tcp)])
    path, spline, derivs, lim, first_order = seen[-1]
    real = jerk_law._passes
    tried = []

    def outer_only(lp, sigma, sigma0, s, dl, from_rest, outer):
        tried.append(outer)
        return real(lp, sigma, sigma0, s, dl, from_rest, outer) if outer else None

    monkeypatch.setattr(jerk_law, "_passes", outer_only)
    retried = jerk_law.grid_law(path, spline, derivs, lim)
    assert tried == [False, True] and retried is not None
    assert dense_ratio(robot, path, spline, derivs, lim, retried) <= 1.0 + 5e-3
    assert retried.duration_s == pytest.approx(first_order.duration_s, rel=1e-3)


#: A second route of scripts/search_grid_collapse.py from the same spot ("pR1_G2_W1->
#: pR1_G7_W1 short 0.05 m", exact floats of its output): back out 0.55 m (A_i), a 0.05 m line
#: (B: the z100 corners at both ends touch), 2.29 m across to 0.55 m out of pR1_G7_W1 (A_j,
#: another configuration), and in. Here every first-order jerk pass stops at an interior
#: node of the first corners (x = 0), with the knots right.
_ACROSS = (0.1901340931514684, -0.08637304231632313, 0.9548034677822035, -0.21151610362705248)
SHORT_LINE_ROUTE = (
    ((1.374583390725709, 1.3845382597836688, 1.3062778325256978), _OUT, (0, 0, 0, 0)),
    ((1.3801179926111378, 1.3351531077376848, 1.311798243684738), _OUT, (0, 0, 0, 0)),
    ((1.6251690210608092, -0.8514327659225236, 1.5562209609806887), _ACROSS, (-1, -1, -1, 0)),
    ((1.84496, -1.05552, 1.0952), _ACROSS, (-1, -1, -1, 0)),
)
#: pR1_G2_W1 as r1.mod writes it, where the route starts at rest.
SPOT_G2_W1 = ((1.35822, 1.60552, 0.80289), _OUT)


def test_short_line_route_needs_the_outer_retry(monkeypatch, robot, kin):
    # The case the outer retry is for: the first-order passes find no law (each stops inside
    # the path), the retry does; the law keeps every limit on the independent 20 kHz grid
    # (0.5 %, as above) and lies between TOPP-RA's jerk-free optimum (0.5 %) and 1.5x it
    # (measured: 2.501 s against 1.872 s, 1.34x). Without the retry the section law timed
    # it: 3.057 s (3.041 s before the knots were right).
    ins = [
        movel(
            kin,
            None,
            2.5,
            zone(100) if k < 3 else FINE,
            line=k + 1,
            tool=STATION_GUN,
            target=robtarget(p, q, f"p{k}", conf),
        )
        for k, (p, q, conf) in enumerate(SHORT_LINE_ROUTE)
    ]
    spot = frame_matrix(robtarget(*SPOT_G2_W1).frame) @ np.linalg.inv(
        frame_matrix(STATION_GUN.tframe)
    )
    start = solve_ik(kin, spot, (0, 0, 0, 0))
    real, tried = jerk_law._passes, []

    def spy(*args, **kwargs):
        best = real(*args, **kwargs)
        tried.append((kwargs["outer"], best is not None))
        return best

    monkeypatch.setattr(jerk_law, "_passes", spy)
    grid = time_law.LAWS_USED["grid"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", MotionFallbackWarning)
        _, seen = planned_laws(monkeypatch, robot, ins, start)
    assert tried == [(False, False), (True, True)]
    assert time_law.LAWS_USED["grid"] == grid + 1
    path, spline, derivs, lim, law = seen[-1]
    assert dense_ratio(loaded_robot(robot, ins), path, spline, derivs, lim, law) <= 1.0 + 5e-3
    reference = topp_reference_s(monkeypatch, path, spline, derivs, lim)
    assert reference * (1 - 5e-3) <= law.duration_s <= 1.5 * reference


def first_pass_lps(monkeypatch, robot, kin, v_tcp):
    """The last grid law of a MoveL A -> B at ``v_tcp``: its second-order LP (solved), a
    function that builds a fresh jerk LP like the law's, and σ of its first jerk pass."""
    _, seen = planned_laws(monkeypatch, robot, [movel(kin, Q_B, v_tcp)])
    path, spline, derivs, lim, _ = seen[-1]
    built, first_sigma = [], []

    class Recording(jerk_law.GridLP):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            built.append((self, args, kwargs))

    real = jerk_law._passes

    def spy(lp, sigma, *args, **kwargs):
        first_sigma.append(sigma.copy())
        return real(lp, sigma, *args, **kwargs)

    with monkeypatch.context() as m:
        m.setattr(jerk_law, "GridLP", Recording)
        m.setattr(jerk_law, "_passes", spy)
        assert jerk_law.grid_law(path, spline, derivs, lim) is not None
    (second, _, _), (_, args, kwargs) = built
    assert second.jerk_rows.size == 0  # the second-order LP, solved once, at its optimum
    return second, lambda: jerk_law.GridLP(*args, **kwargs), first_sigma[0]


@pytest.mark.parametrize("v_tcp", [0.5, 2.0])
def test_first_pass_start_basis_reaches_the_slack_starts_optimum(monkeypatch, robot, kin, v_tcp):
    # The first jerk pass starts from the second-order LP's basis (GridLP.start_from), not
    # from HiGHS's slack basis: the same LP, so both reach the same optimal objective (1e-7
    # relative: HiGHS's primal and dual feasibility tolerances, 1e-7, bound how far two
    # optimal bases' objectives can be apart; measured: 5.9e-10 and 3.1e-10 here), and the
    # start is what makes it cheaper, in fewer simplex iterations (measured: 144 against 492
    # at v 0.5, 232 against 697 at v 2.0).
    second, build, sigma = first_pass_lps(monkeypatch, robot, kin, v_tcp)
    objective, iterations = [], []
    for start in (True, False):
        lp = build()
        if start:
            lp.start_from(second)
        hold_every_row(lp)
        assert lp.solve(sigma) is not None
        info = lp.highs.getInfo()
        objective.append(info.objective_function_value)
        iterations.append(info.simplex_iteration_count)
    assert objective[0] == pytest.approx(objective[1], rel=1e-7)
    assert iterations[0] < iterations[1]


@pytest.mark.parametrize("v_tcp", [0.5, 2.0])
def test_row_scaled_pass_reaches_highs_scaled_optimum(monkeypatch, robot, kin, v_tcp):
    # HiGHS gets the jerk LP with its rows scaled by powers of 2 (each row's largest
    # coefficient in [1, 2), exactly) and its own scaling off. The same pass on the unscaled
    # LP with HiGHS's own scaling reaches the same optimum: the objective to 1e-7 relative
    # (HiGHS's feasibility tolerances, as above), and the row-scaled optimum keeps every
    # unscaled row to 1e-6 of its largest finite bound (10x HiGHS's primal feasibility
    # tolerance, 1e-7, which it holds on the scaled rows; measured: 2.5e-8 and 1.5e-12).
    second, build, sigma = first_pass_lps(monkeypatch, robot, kin, v_tcp)
    scaled, plain = build(), build()
    data = plain.matrix[2] / plain.row_scale[plain.matrix[1]]  # the unscaled coefficients
    plain.row_scale = np.ones_like(plain.row_scale)
    plain.matrix = plain.sub = (plain.matrix[0], plain.matrix[1], data)
    plain.highs.setOptionValue("simplex_scale_strategy", 1)
    top = np.zeros(len(scaled.row_lower))
    np.maximum.at(top, scaled.matrix[1], np.abs(scaled.matrix[2]))
    assert np.all((top >= 1.0) & (top < 2.0))  # every row has a nonzero coefficient here
    for lp in (scaled, plain):
        lp.start_from(second)
    x, u = scaled.solve(sigma)
    assert plain.solve(sigma) is not None
    objective = [lp.highs.getInfo().objective_function_value for lp in (scaled, plain)]
    assert objective[0] == pytest.approx(objective[1], rel=1e-7)
    indptr, index, _ = plain.matrix
    column = np.repeat(np.arange(len(indptr) - 1), np.diff(indptr))
    act = np.bincount(index, data * np.r_[x, u][column], minlength=len(plain.row_lower))
    bounds = np.abs(np.c_[plain.row_lower, plain.row_upper])
    size = np.maximum(np.max(np.where(np.isfinite(bounds), bounds, 0.0), axis=1), 1.0)
    excess = np.maximum(act - plain.row_upper, plain.row_lower - act) / size
    assert np.max(excess) <= 1e-6


class CountedRuns:
    """An LP's HiGHS object that keeps the number of rows of each run()."""

    def __init__(self, highs):
        self.highs, self.rows = highs, []

    def __getattr__(self, name):
        return getattr(self.highs, name)

    def run(self):
        self.rows.append(self.highs.getNumRow())
        return self.highs.run()


def hold_every_row(lp):
    """Make a fresh LP's first pass hold every row, instead of those of its guess."""
    lp._hold_rows(np.ones(len(lp.lazy_rows), bool))


def whole_lp_objective(second, build, sigma):
    """The optimal objective of one pass on the whole LP from the second-order LP's basis."""
    lp = build()
    lp.start_from(second)
    hold_every_row(lp)
    assert lp.solve(sigma) is not None
    return lp.highs.getInfo().objective_function_value


@pytest.mark.parametrize("v_tcp", [0.5, 2.0])
def test_lazy_rows_passes_reach_the_whole_lps_optimum(monkeypatch, robot, kin, v_tcp):
    # After the first pass the passes hold only the rows near a bound (grid_lp's lazy rows):
    # each pass's optimum is that of the whole LP with the same σ (1e-7 relative, HiGHS's
    # tolerances as above; measured: 4.7e-9 at most), on an LP of well under 60 % of the
    # rows (measured: 21 % at v 0.5, 34 % at v 2.0).
    second, build, sigma = first_pass_lps(monkeypatch, robot, kin, v_tcp)
    lp = build()
    lp.start_from(second)
    cap = np.sqrt(lp.x_top)
    for k in range(5):
        x, _ = lp.solve(sigma)
        objective = lp.highs.getInfo().objective_function_value
        assert objective == pytest.approx(whole_lp_objective(second, build, sigma), rel=1e-7)
        assert len(lp.rows) < 0.6 * len(lp.row_lower)
        sigma = np.minimum(cap, (1.0 + 0.3 * 0.5**k) * np.sqrt(x))


@pytest.mark.parametrize("v_tcp", [0.5, 2.0])
@pytest.mark.parametrize("reach", [grid_lp.GUESS_REACH, 0])
def test_first_pass_on_its_guess_reaches_the_whole_lps_optimum(
    monkeypatch, robot, kin, v_tcp, reach
):
    # The first jerk pass holds only the rows near a bound on its guess (the law that follows
    # σ exactly), those within GUESS_REACH nodes along a joint, and those that its optimum
    # then breaks: it ends at the whole LP's optimum (the objective to 1e-7 relative, HiGHS's
    # tolerances as above; measured: 1.3e-9 and 2.3e-10, two optimal vertices apart by 3e-5
    # of the largest x at v 0.5), from an LP of well under 90 % of the rows (measured: 50 %
    # at v 0.5; 76 % at v 2.0, then 81 % in a second run). With no reach and only the rows
    # at a bound on the guess (LAZY_SHARE 1) the guess misses rows that the optimum needs:
    # the pass adds them and solves again (measured: 3 and 6 runs) to the same optimum.
    monkeypatch.setattr(grid_lp, "GUESS_REACH", reach)
    if reach == 0:
        monkeypatch.setattr(grid_lp, "LAZY_SHARE", 1.0)
    second, build, sigma = first_pass_lps(monkeypatch, robot, kin, v_tcp)
    lp, whole = build(), build()
    lp.highs = counted = CountedRuns(lp.highs)
    for one in (lp, whole):
        one.start_from(second)
    hold_every_row(whole)
    assert lp.solve(sigma) is not None and whole.solve(sigma) is not None
    if reach:
        assert counted.rows[0] < 0.9 * len(lp.row_lower)
    else:
        assert len(counted.rows) > 1  # rows joined: the pass was solved again
    objective = [h.getInfo().objective_function_value for h in (counted, whole.highs)]
    assert objective[0] == pytest.approx(objective[1], rel=1e-7)


def test_pass_that_breaks_rows_it_does_not_hold_adds_them(monkeypatch, robot, kin):
    # With the lazy rows cut to those at a bound (LAZY_SHARE 1, no reach), a pass at a σ 30 %
    # above the last law's speed (jerk ranges ±j/σ tighter by 1/1.3) breaks rows the LP does
    # not hold: it adds them and solves again (measured: 327 rows, then 405), and ends at the
    # whole LP's optimum (1e-7, as above).
    monkeypatch.setattr(grid_lp, "LAZY_SHARE", 1.0)
    monkeypatch.setattr(grid_lp, "LAZY_REACH", 0)
    second, build, sigma = first_pass_lps(monkeypatch, robot, kin, 2.0)
    lp = build()
    lp.start_from(second)
    x, _ = lp.solve(sigma)
    held = len(lp.rows)
    sigma = np.minimum(np.sqrt(lp.x_top), 1.3 * np.sqrt(x))
    assert lp.solve(sigma) is not None
    assert len(lp.rows) > held  # rows joined: the pass was solved again
    objective = lp.highs.getInfo().objective_function_value
    assert objective == pytest.approx(whole_lp_objective(second, build, sigma), rel=1e-7)


def test_pass_after_an_infeasible_one_reaches_the_optimum(monkeypatch, robot, kin):
    # Each pass hands HiGHS the whole LP and the last pass's basis. A pass whose LP has no
    # solution (here a node's x bound below its lower bound 0, bounds that cross) gives None
    # and leaves the basis as it was; the next pass, with the bound back, reaches the optimum
    # that a fresh LP reaches (1e-7 relative, HiGHS's tolerances as above).
    second, build, sigma = first_pass_lps(monkeypatch, robot, kin, 2.0)
    lp, fresh = build(), build()
    lp.start_from(second)
    fresh.start_from(second)
    assert lp.solve(sigma) is not None and fresh.solve(sigma) is not None
    x_top = lp.x_top[5]
    lp.x_top[5] = -1.0
    assert lp.solve(sigma) is None
    lp.x_top[5] = x_top
    assert lp.solve(sigma) is not None
    objective = [h.getInfo().objective_function_value for h in (lp.highs, fresh.highs)]
    assert objective[0] == pytest.approx(objective[1], rel=1e-7)
