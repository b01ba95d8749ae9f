"""Torque-limited acceleration limits: safe on a dense grid, monotone in the tool, maximal."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

from robots import ParameterFileError, Tool
from robots.model.dynamic_limits import (
    DESIGN_GRID_SEED,
    DESIGN_GRID_SIZE,
    TORQUE_MARGIN,
    PathTorque,
    torque_bound_at_rest_nm,
    torque_constraint_rows,
    torque_limited_accelerations,
    working_range_grid,
)

CASES = [("irb6640", "spot_gun"), ("irb6640", "none"), ("ur5", None), ("ur10", None)]


def scaled_tool(tool: Tool, factor: float) -> Tool:
    """The same tool with mass and inertia times ``factor`` (same COM and TCP)."""
    return Tool(
        f"{tool.name}_x{factor:g}",
        tool.mass_kg * factor,
        tool.com_flange_m,
        tool.inertia_com_flange_kgm2 * factor,
        tool.transform_flange_to_tcp,
        {},
    )


@pytest.mark.parametrize(("name", "tool"), CASES)
def test_limit_accelerations_need_at_most_the_motor_torque_on_a_dense_grid(name, tool, robot_cache):
    """At rest, every axis at ±its limit in the worst sign combination, on 4096 configurations
    of another seed than the design grid (512 points, seed 0): the torque never exceeds
    N·τ_m,max. The design kept 10 % and the viscous friction at top speed in reserve, which
    also covers the configurations the design grid did not see."""
    robot = robot_cache(name, tool)
    q = working_range_grid(robot.mechanical_limits, 4096, DESIGN_GRID_SEED + 12345)
    tau = torque_bound_at_rest_nm(
        robot.pin_model, robot.drive, robot.balancer, q, robot.limits.max_acceleration_rad_s2
    )
    assert np.all(tau <= robot.limits.max_torque_nm)  # strict physical limit, no tolerance


@pytest.mark.parametrize(("name", "tool"), CASES[:2])
def test_worst_sign_bound_equals_the_worst_of_all_sign_combinations(name, tool, robot_cache, rng):
    """Independent computation: RNEA with every one of the 2⁶ sign patterns of the limit
    accelerations; the largest |τ_j| + τ_c,j over them is the bound Σ|A_jk|a_k + |g_j| + τ_c,j."""
    robot = robot_cache(name, tool)
    a = robot.limits.max_acceleration_rad_s2
    data = robot.new_pin_data()
    zero = np.zeros(robot.dof)
    rotor = robot.drive.reflected_rotor_inertia_kgm2
    q_all = working_range_grid(robot.mechanical_limits, 16, int(rng.integers(1000)))
    bound = torque_bound_at_rest_nm(robot.pin_model, robot.drive, robot.balancer, q_all, a)
    for q, expected in zip(q_all, bound, strict=True):
        worst = np.zeros(robot.dof)
        for signs in itertools.product([-1.0, 1.0], repeat=robot.dof):
            qdd = np.array(signs) * a
            tau = pin.rnea(robot.pin_model, data, q, zero, qdd) + rotor * qdd
            worst = np.maximum(worst, np.abs(tau - robot.balancer_torque_nm(q)))
        worst += robot.drive.coulomb_friction_nm
        assert np.allclose(worst, expected, rtol=1e-10, atol=0)  # two routes, float rounding


def test_heavier_tool_never_gives_higher_limits(robot_cache):
    gun = robot_cache("irb6640", "spot_gun")
    limits = [robot_cache("irb6640", "none").limits.max_acceleration_rad_s2]
    for factor in (0.5, 1.0, 1.5):
        limits.append(gun.with_tool(scaled_tool(gun.tool, factor)).limits.max_acceleration_rad_s2)
    for lighter, heavier in itertools.pairwise(limits):
        assert np.all(heavier <= lighter)
        assert np.any(heavier < 0.9 * lighter)  # and the load does matter
    assert np.allclose(limits[2], gun.limits.max_acceleration_rad_s2, rtol=0, atol=0)


@pytest.mark.parametrize(("name", "tool"), CASES)
def test_limits_are_a_maximal_box_within_the_cap(name, tool, robot_cache):
    """No axis below its cap can grow by 1 % without breaking (★) on the design grid, and
    every limit is at most the mechanical cap of limits.toml."""
    robot = robot_cache(name, tool)
    a = robot.limits.max_acceleration_rad_s2
    cap = robot.mechanical_limits.max_acceleration_rad_s2
    assert np.all(a <= cap)
    q = working_range_grid(robot.mechanical_limits, DESIGN_GRID_SIZE, DESIGN_GRID_SEED)
    rows, rhs = torque_constraint_rows(
        robot.pin_model, robot.drive, robot.limits, robot.balancer, q, TORQUE_MARGIN
    )
    assert np.all(rows @ a <= rhs)  # inside the polytope, exactly (the solver scales back in)
    for j in np.flatnonzero(a < 0.99 * cap):
        grown = a.copy()
        grown[j] *= 1.01
        assert np.any(rows @ grown > rhs), f"axis {j + 1} could grow"


@pytest.mark.parametrize("name", ["irb6640", "ur5", "ur10"])
def test_gravity_and_inertia_do_not_depend_on_axis_1(name, robot_cache, rng):
    """Why the grid holds q1 = 0: axis 1 turns about the vertical, the direction of gravity."""
    robot = robot_cache(name)
    data = robot.new_pin_data()
    for q in working_range_grid(robot.mechanical_limits, 8, int(rng.integers(1000))):
        turned = q.copy()
        turned[0] = rng.uniform(-np.pi, np.pi)
        m0 = pin.crba(robot.pin_model, data, q).copy()
        g0 = pin.computeGeneralizedGravity(robot.pin_model, data, q).copy()
        m1 = pin.crba(robot.pin_model, data, turned)
        g1 = pin.computeGeneralizedGravity(robot.pin_model, data, turned)
        scale = np.abs(m0).max()
        assert np.allclose(m1, m0, rtol=0, atol=1e-12 * scale)  # float rounding of the rotation
        assert np.allclose(g1, g0, rtol=0, atol=1e-12 * np.abs(g0).max() + 1e-9)


def test_a_tool_too_heavy_to_hold_is_refused(robot_cache):
    gun = robot_cache("irb6640", "spot_gun")
    too_heavy = scaled_tool(gun.tool, 6.0)  # 900 kg, far above the rated 235 kg
    with pytest.raises(ParameterFileError, match=r"joint \d: holding the arm and tool"):
        gun.with_tool(too_heavy)


def test_margin_must_be_a_share(robot_cache):
    robot = robot_cache("irb6640", "spot_gun")
    q = working_range_grid(robot.mechanical_limits, 4, 0)
    with pytest.raises(ValueError, match="torque_margin"):
        torque_limited_accelerations(
            robot.pin_model, robot.drive, robot.limits, robot.balancer, q, torque_margin=1.5
        )


def test_path_torque_coefficients_memo_is_a_fresh_computation_per_model(robot_cache, rng):
    """The memo of path_torque_coefficients: a repeated call returns the doubles of a fresh
    computation (bit-identical, read-only), and a robot carrying another tool on the same
    q, q′, q″ gets its own coefficients, never the first robot's (its ids differ; a model
    with a heavier tool needs more torque for the same motion, so a stale hit would show)."""
    import robots.model.dynamic_limits as dl

    gun = robot_cache("irb6640", "spot_gun")
    bare = robot_cache("irb6640", "none")
    q = rng.uniform(-1.0, 1.0, (40, 6))
    d1, d2 = rng.normal(size=(40, 6)), rng.normal(size=(40, 6))

    def coeffs(robot):
        return dl.path_torque_coefficients(robot.pin_model, robot.drive, robot.balancer, q, d1, d2)

    first = coeffs(gun)
    again = coeffs(gun)
    dl._COEFFICIENTS.entries.clear()
    fresh = coeffs(gun)
    for x, y, z in zip(first, again, fresh, strict=True):
        assert np.array_equal(x, z) and np.array_equal(y, z) and not x.flags.writeable
    other = coeffs(bare)
    assert not np.allclose(other[2], first[2])  # the gun's weight is in c = g − τ_bal


def random_path_torque(rng, n: int = 40, dof: int = 6) -> PathTorque:
    """A path torque bound on a random non-uniform grid: coefficients of both signs, ranges
    lower < 0 < upper of 1-100 N·m."""
    s = np.concatenate([[0.0], np.cumsum(rng.uniform(0.001, 0.05, n - 1))])
    a, b = rng.normal(0.0, 50.0, (2, n, dof))
    lower, upper = -rng.uniform(1.0, 100.0, (n, dof)), rng.uniform(1.0, 100.0, (n, dof))
    return PathTorque(s, a, b, lower, upper)


def per_sample_ratio(torque: PathTorque, s, sd, sdd) -> np.ndarray:
    """Each sample's largest (a·s̈ + b·ṡ²)/bound over the joints, interpolating every
    coefficient column by np.interp (independent of PathTorque.at)."""
    cols = [
        np.column_stack([np.interp(s, torque.s, x[:, j]) for j in range(x.shape[1])])
        for x in (torque.a, torque.b, torque.lower, torque.upper)
    ]
    a, b, lower, upper = cols
    dyn = a * sdd[:, None] + b * (sd**2)[:, None]
    return np.max(np.where(dyn >= 0.0, dyn / upper, dyn / lower), axis=1)


def test_ratio_bound_is_never_below_the_ratio(rng):
    # On 20 000 random states along the grid and 1 cm beyond both ends (held at the end
    # values), each sample's bound is at least its exact ratio (1e-12 relative: np.interp's
    # rounding against at's), and the largest of them is PathTorque.ratio. Where nothing
    # varies and nothing cancels (one joint, constant a, b > 0 and room, s̈ ≥ 0) the bound
    # is the ratio itself (1e-15: one rounding apart).
    for _ in range(5):
        torque = random_path_torque(rng)
        s = rng.uniform(-0.01, torque.s[-1] + 0.01, 20_000)
        sd, sdd = rng.uniform(0.0, 3.0, len(s)), rng.normal(0.0, 20.0, len(s))
        exact = per_sample_ratio(torque, s, sd, sdd)
        bound = torque.ratio_bound(s, sd, sdd)
        assert np.all(bound >= exact * (1 - 1e-12))
        # and the ratio itself (PathTorque.at's gathers) is the interpolated one
        assert torque.ratio(s, sd, sdd) == pytest.approx(float(np.max(exact)), rel=1e-12)
    grid = np.linspace(0.0, 1.0, 11)[:, None]
    ones = np.ones_like(grid)
    flat = PathTorque(grid[:, 0], 2.0 * ones, 3.0 * ones, -5.0 * ones, 5.0 * ones)
    s = rng.uniform(0.0, 1.0, 1000)
    sd, sdd = rng.uniform(0.0, 3.0, len(s)), rng.uniform(0.0, 20.0, len(s))
    np.testing.assert_allclose(
        flat.ratio_bound(s, sd, sdd), per_sample_ratio(flat, s, sd, sdd), rtol=1e-15
    )


def test_ratio_above_is_the_ratio_wherever_it_reaches_the_floor(rng):
    # ratio_above evaluates only the samples whose bound reaches the floor: at floors at and
    # below the exact ratio it returns the very double of ratio; above it, a value that is
    # at most the ratio (so below the floor), as the check that uses it needs.
    for _ in range(5):
        torque = random_path_torque(rng)
        s = rng.uniform(0.0, torque.s[-1], 5000)
        sd, sdd = rng.uniform(0.0, 3.0, len(s)), rng.normal(0.0, 20.0, len(s))
        r = torque.ratio(s, sd, sdd)
        for share in (0.0, 0.5, 0.999, 1.0):
            assert torque.ratio_above(s, sd, sdd, share * r) == r
        for share in (1.001, 2.0, np.inf):
            assert torque.ratio_above(s, sd, sdd, share * r) <= r
