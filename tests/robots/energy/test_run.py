"""A run end to end: the three data sets, their definitions, and the public measurements."""

from __future__ import annotations

import dataclasses
import json

import h5py
import numpy as np
import pytest

from robots import load_robot
from robots.energy.plant import PlantDeviations
from robots.energy.record import BREAKDOWN_TERMS
from robots.energy.rules import DatasetRules
from robots.energy.run import (
    RunError,
    dc_side_run,
    idle_power_w,
    in_motion,
    run_trajectory,
    standstill_power,
)
from robots.energy.run_file import RUN_FILE_SCHEMA, write_run_file
from robots.errors import MotionError
from robots.motion.joint_move import joint_move, joint_moves
from robots.motion.trajectory import Trajectory

DEG = np.pi / 180.0
#: a fast large move that loads every main axis: J1 150°, J2 40°, J3 50°, J5 60°, there and back
Q_A = DEG * np.array([-75.0, -10.0, 10.0, 0.0, -30.0, 0.0])
Q_B = DEG * np.array([75.0, 30.0, 60.0, 0.0, 30.0, 0.0])


@pytest.fixture(scope="module")
def robot():
    return load_robot("irb6640")


@pytest.fixture(scope="module")
def fast(robot):
    traj = joint_moves(robot, [Q_A, Q_B, Q_A], hold_s=0.1)
    return run_trajectory(traj, robot, seed=1)


@pytest.fixture(scope="module")
def slow(robot):
    traj = joint_moves(robot, [Q_A, Q_B, Q_A], hold_s=0.1, time_scale=1.5)
    return run_trajectory(traj, robot, seed=1)


def _still(robot, q, seconds=0.5):
    n = int(seconds * 1000) + 1
    z = np.zeros((n, robot.dof))
    z3 = np.zeros((n, 3))
    return Trajectory(
        t=1e-3 * np.arange(n),
        q=np.tile(q, (n, 1)),
        qd=z,
        qdd=z,
        qddd=z,
        tcp_position=z3,
        tcp_velocity=z3,
        tcp_acceleration=z3,
        tcp_jerk=z3,
        instruction_index=np.zeros(n, dtype=np.int64),
    )


def test_breakdown_sums_to_the_input(fast):
    for name, ds in fast.datasets.items():
        assert set(ds.breakdown_j) == set(BREAKDOWN_TERMS)
        # every joule from the grid is accounted for (rounding only)
        assert abs(sum(ds.breakdown_j.values()) - ds.input_energy_j) < 1e-9 * ds.input_energy_j
        for term in (
            "friction",
            "gear",
            "copper",
            "iron",
            "inverter",
            "cabinet",
            "brakes",
            "bleeder",
            "rectifier",
        ):
            assert ds.breakdown_j[term] >= 0.0, (name, term)
        # a closed cycle from rest to rest: no net mechanical work (1 % of the friction work)
        assert abs(ds.breakdown_j["mechanical"]) < 0.01 * ds.breakdown_j["friction"]
        # the reducer's load-dependent loss is there and of the order μ ≈ 0.1 of the load's
        # gross work: between 1 % and 50 % of the friction work on this fast round trip
        assert 0.01 * ds.breakdown_j["friction"] < ds.breakdown_j["gear"]
        assert ds.breakdown_j["gear"] < 0.5 * ds.breakdown_j["friction"]


def test_gear_loss_is_a_loss_on_every_sample(fast):
    d = fast.chains["simulated"].drive
    assert np.all(d.gear_loss_w >= 0.0)  # μ·|τ_load|·|q̇|, exactly
    assert np.max(d.gear_loss_w) > 100.0  # hundreds of watts at the fast move's peak


def test_dc_side_energy_definition(fast):
    for name in ("simulated", "torque_based"):
        ds = fast.datasets[name]
        chain = fast.chains[name]
        total = np.sum(chain.drive.dc_power_w, axis=1)
        # the default rule clips the axes' sum on the DC link, computed here on its own
        assert ds.energy_j == pytest.approx(np.trapezoid(np.maximum(total, 0.0), chain.t_s))
        assert ds.regenerated_j == pytest.approx(
            np.trapezoid(np.maximum(-total, 0.0), chain.t_s), rel=1e-9
        )
        assert ds.peak_power_w == pytest.approx(float(np.max(total)))
        net = np.trapezoid(total, chain.t_s)
        assert ds.energy_j > net  # the fast move regenerates: the negative parts are left out
        assert abs(ds.recuperated_j - (ds.regenerated_j - ds.bleeder_j)) < 1e-9
        assert ds.peak_power_w >= ds.energy_j / ds.duration_s


@pytest.mark.parametrize(
    "rules",
    [
        DatasetRules(),
        DatasetRules(negative_power_clip="per_axis"),
        DatasetRules(brake_engage_after_s=0.05),
    ],
)
def test_dc_side_run_is_run_trajectory_without_the_supply(robot, fast, rules):
    # the same torques, plant and drive model: every number the same double (no tolerance),
    # under each clip rule and brake rule (the brakes change the drives' energised samples)
    traj = fast.trajectory
    full = run_trajectory(traj, robot, seed=3, rules=rules)
    for datasets in (("simulated",), ("torque_based",), ("simulated", "torque_based")):
        points = dc_side_run(traj, robot, seed=3, datasets=datasets, rules=rules)
        assert sorted(points) == sorted(datasets)
        for name, point in points.items():
            ds = full.datasets[name]
            t, power = full.dataset_power_w(name)
            assert point.energy_j == ds.energy_j
            assert point.peak_power_w == ds.peak_power_w
            assert point.duration_s == ds.duration_s
            assert np.array_equal(point.t_s, t) and np.array_equal(point.power_w, power)
    with pytest.raises(RunError, match="measured"):
        dc_side_run(traj, robot, datasets=("measured",))


@pytest.mark.parametrize("rules", [DatasetRules(), DatasetRules.servo_holding()])
def test_clip_on_the_sum_never_exceeds_the_clip_per_axis(robot, fast, slow, rules):
    # Σ_i max(P_i, 0) ≥ max(Σ_i P_i, 0) at every instant, so in energy and in peak
    for traj in (fast.trajectory, slow.trajectory):
        per_axis = run_trajectory(
            traj,
            robot,
            seed=1,
            rules=dataclasses.replace(rules, negative_power_clip="per_axis"),
        )
        on_sum = run_trajectory(traj, robot, seed=1, rules=rules)
        for name in ("simulated", "torque_based"):
            a, b = on_sum.datasets[name], per_axis.datasets[name]
            assert a.energy_j <= b.energy_j
            assert a.peak_power_w <= b.peak_power_w
            # the clip is bookkeeping: the chain behind it and the AC input are the same
            assert a.input_energy_j == b.input_energy_j
            # the gap is the power one axis hands another over the link: > 1 % here
            assert a.energy_j < 0.99 * b.energy_j
        assert on_sum.datasets["measured"].energy_j == per_axis.datasets["measured"].energy_j


def test_measured_is_the_ac_input_seen_by_the_analyser(fast):
    ms = fast.datasets["measured"]
    tb = fast.datasets["torque_based"]
    n = fast.analyser.power_w.shape[0]
    T = n * fast.analyser.sample_s
    # analyser bounds: 0.1 % gain, 11 W offset, 22 W noise per sample, 0.68 W resolution
    bound = 0.001 * tb.input_energy_j + 11.0 * T + 5 * 22.0 * np.sqrt(n) * fast.analyser.sample_s
    assert abs(ms.energy_j - tb.input_energy_j) < bound
    assert ms.energy_minus_idle_j == pytest.approx(ms.energy_j - ms.idle_power_w * T, rel=1e-12)
    assert ms.peak_power_w == pytest.approx(float(fast.analyser.power_w.max()))


def test_measured_minus_idle_removes_cabinet_and_brakes(fast):
    ms = fast.datasets["measured"]
    cal = fast.analyser.calibration
    T = fast.analyser.power_w.shape[0] * fast.analyser.sample_s
    eta = load_robot("irb6640").supply.rectifier_efficiency
    # L331: the idle use of the brakes and the control system, from the breakdown's own
    # cabinet and brakes terms (DC side, through the rectifier) as the analyser reads them
    idle = (1 + cal.gain) * (ms.breakdown_j["cabinet"] + ms.breakdown_j["brakes"]) / eta
    idle += cal.offset_w * T
    assert ms.energy_minus_idle_j == pytest.approx(ms.energy_j - idle, rel=1e-9)
    # with the default rule the brakes stay released through the 0.1 s holds: the idle
    # power is cabinet + 90 W of brakes over the rectifier, ≈ 347 W
    assert fast.idle_power_w == pytest.approx((250.0 + 90.0) / 0.98)


def test_same_seed_same_numbers(robot, fast):
    again = run_trajectory(fast.trajectory, robot, seed=1)
    other = run_trajectory(fast.trajectory, robot, seed=2, datasets=("torque_based",))
    for name in fast.datasets:
        assert again.datasets[name].to_json() == fast.datasets[name].to_json()
    assert other.datasets["torque_based"].energy_j != fast.datasets["torque_based"].energy_j


def test_zero_deviations_torque_based_equals_simulated(robot, fast):
    nominal = run_trajectory(
        fast.trajectory,
        robot,
        seed=1,
        deviations=PlantDeviations.none(robot),
        datasets=("simulated", "torque_based"),
    )
    sim = nominal.datasets["simulated"]
    tb = nominal.datasets["torque_based"]
    # the only gap left is the servo's small correction (tracking error < 0.1 mrad)
    assert np.all(nominal.plant.tracking_error_max_rad < 1e-4)
    assert tb.energy_j == pytest.approx(sim.energy_j, rel=0.01)
    assert tb.peak_power_w == pytest.approx(sim.peak_power_w, rel=0.02)


def test_standstill_power_with_motors_on(robot):
    # Škoda cell, motors on, standing still: 567–751 W measured; the band 550–800 W allows the
    # spread of poses and tools around that range
    # at weld-like poses (arm reaching forward, the 150 kg gun out on the wrist)
    poses = [
        np.zeros(6),
        Q_A,
        DEG * np.array([30.0, 20.0, -10.0, 0.0, 45.0, 0.0]),
        DEG * np.array([0.0, 40.0, -20.0, 0.0, 60.0, 0.0]),
    ]
    for q in poses:
        p = standstill_power(robot, q, brakes_released=True).ac_power_w
        assert 550.0 < p < 800.0, (q, p)
    # folded back (Q_B) the gravity moments on axes 2 and 3 are smaller: less holding power
    folded = standstill_power(robot, Q_B, brakes_released=True)
    home = standstill_power(robot, np.zeros(6), brakes_released=True)
    assert folded.breakdown_w["copper"] < home.breakdown_w["copper"]
    # brakes engaged (idle): cabinet only, inside the Škoda 218–278 W "brakes applied"
    assert 218.0 < idle_power_w(robot) < 278.0


def test_holding_still_draws_idle_plus_holding_only(robot):
    still = _still(robot, Q_A)
    held = run_trajectory(still, robot, datasets=("simulated",), rules=DatasetRules.servo_holding())
    parked = run_trajectory(
        still, robot, datasets=("simulated",), rules=DatasetRules(brake_engage_after_s=0.0)
    )
    expected = standstill_power(robot, Q_A, brakes_released=True).ac_power_w
    s = held.chains["simulated"].supply
    # 1e-4: the DC link's fixed point is solved to 5.7 mV of 565 V (1e-5), the rest is exact
    np.testing.assert_allclose(s.ac_power_w, expected, rtol=1e-4)
    assert held.datasets["simulated"].energy_j > 0  # holding current on the axes
    p = parked.chains["simulated"].supply.ac_power_w
    np.testing.assert_allclose(p, idle_power_w(robot), rtol=1e-4)
    assert parked.datasets["simulated"].energy_j == 0.0


def test_fast_large_move_draws_kilowatt_peaks(fast):
    for ds in fast.datasets.values():
        assert ds.peak_power_w > 2000.0
    assert fast.datasets["simulated"].bleeder_j > 0.0  # the regeneration overflows the link


def test_slower_move_uses_less_energy(fast, slow):
    for name in ("simulated", "torque_based"):
        a, b = fast.datasets[name].energy_j, slow.datasets[name].energy_j
        # Škoda cell: a 1.5x slower move saves 6–23 %; only the sign is a law of this model
        assert b < a
    a = fast.datasets["measured"].energy_minus_idle_j
    b = slow.datasets["measured"].energy_minus_idle_j
    assert b < a
    assert slow.datasets["simulated"].peak_power_w < fast.datasets["simulated"].peak_power_w


def test_run_file(tmp_path, fast):
    path = tmp_path / "run.h5"
    write_run_file(fast, path)
    with h5py.File(path, "r") as f:
        assert f.attrs["schema"] == RUN_FILE_SCHEMA
        assert f.attrs["seed"] == 1
        assert f.attrs["model_hash"] == fast.model_hash
        back = Trajectory.from_hdf5(f["trajectory"])
        np.testing.assert_array_equal(back.q, fast.trajectory.q)
        assert (
            f["datasets/simulated/axis_power_w"].shape
            == fast.chains["simulated"].drive.dc_power_w.shape
        )
        assert f["datasets/measured/ac_power_w"].shape == fast.analyser.power_w.shape
        assert f["datasets/torque_based/dc_link/voltage_v"].attrs["unit"] == "V"
        assert f["datasets/measured"].attrs["energy_j"] == fast.datasets["measured"].energy_j
        assert json.loads(f.attrs["dataset_rules_json"]) == DatasetRules().to_json()
    js = fast.to_json()
    for name in ("simulated", "torque_based", "measured"):
        for key in (
            "energy_j",
            "peak_power_w",
            "duration_s",
            "mean_abs_jerk_m_s3",
            "recuperated_j",
            "bleeder_j",
            "breakdown_j",
        ):
            assert key in js["datasets"][name]
    assert "energy_minus_idle_j" in js["datasets"]["measured"]
    assert js["dataset_rules"] == {
        "negative_power_clip": "dc_link",
        "idle": "cabinet_and_brakes",
        "brake_engage_after_s": 5.0,
    }


def test_bad_input(robot, fast):
    with pytest.raises(RunError, match="unknown data set 'simulted'"):
        run_trajectory(fast.trajectory, robot, datasets=("simulted",))
    t = fast.trajectory
    bent = Trajectory(
        t=t.t + 1e-4 * (np.arange(t.n_samples) % 2),
        q=t.q,
        qd=t.qd,
        qdd=t.qdd,
        qddd=t.qddd,
        tcp_position=t.tcp_position,
        tcp_velocity=t.tcp_velocity,
        tcp_acceleration=t.tcp_acceleration,
        tcp_jerk=t.tcp_jerk,
        instruction_index=t.instruction_index,
    )
    with pytest.raises(RunError, match="uniformly spaced"):
        run_trajectory(bent, robot, datasets=("simulated",))
    with pytest.raises(RunError, match="negative_power_clip must be one of dc_link, per_axis"):
        DatasetRules(negative_power_clip="sum")
    with pytest.raises(RunError, match="brake_engage_after_s must be >= 0 s, got -1"):
        DatasetRules(brake_engage_after_s=-1.0)
    with pytest.raises(RunError, match="idle must be one of"):
        DatasetRules(idle="brakes")


def test_a_weld_standstill_draws_the_servo_holding_power(robot):
    # a 1.4 s weld between two moves: shorter than the 5 s after which the brakes engage,
    # so the servo holds the arm and the input is the standstill model's holding power
    q_weld = DEG * np.array([30.0, 20.0, -10.0, 0.0, 45.0, 0.0])
    traj = joint_moves(robot, [Q_A, q_weld, Q_A], hold_s=1.4)
    held = run_trajectory(traj, robot, datasets=("simulated",))
    parked = run_trajectory(
        traj, robot, datasets=("simulated",), rules=DatasetRules(brake_engage_after_s=0.05)
    )
    moving = np.flatnonzero(in_motion(traj))
    gap = int(np.argmax(np.diff(moving)))  # the weld: the standstill between the two moves
    t_stop, t_start = traj.t[moving[gap]], traj.t[moving[gap + 1]]
    assert t_start - t_stop == pytest.approx(1.4, abs=3e-3)  # ± a sample at each end
    # the middle of the weld, 0.3 s after the stop and 0.3 s before the next start. The
    # load on the DC link is compared, not the grid's input: after a regenerating stop the
    # capacitor (charged towards the bleeder's 790 V) feeds the load for up to a second
    # while the diodes block
    t_weld = traj.t[(traj.t > t_stop + 0.3) & (traj.t < t_start - 0.3)]
    assert t_weld.size > 700
    holding = standstill_power(robot, q_weld, brakes_released=True)
    parked_power = standstill_power(robot, q_weld, brakes_released=False)
    for rec, expected in ((held, holding.dc_load_w), (parked, parked_power.dc_load_w)):
        s = rec.chains["simulated"].supply
        # the same drive model on both sides, one at the pose alone: to round-off
        np.testing.assert_allclose(np.interp(t_weld, s.t_s, s.axis_power_w), expected, rtol=1e-9)
    # parked: the axes draw nothing, the cabinet is fed beside the link
    assert parked_power.dc_load_w == pytest.approx(0.0, abs=1e-9)
    assert parked_power.ac_power_w == pytest.approx(
        robot.supply.cabinet_power_w / robot.supply.rectifier_efficiency
    )
    # holding a 150 kg gun at a weld pose costs hundreds of watts over the parked brakes
    assert held.datasets["simulated"].energy_j > parked.datasets["simulated"].energy_j + 300.0


def test_one_way_move_mechanical_term_is_the_potential_drop(robot):
    traj = joint_move(robot, Q_A, Q_B, hold_before_s=0.1, hold_after_s=0.1)
    rec = run_trajectory(traj, robot, datasets=("simulated",))
    from robots.model.dynamics import mechanical_energy

    e = mechanical_energy(robot, traj.q, traj.qd).total_j
    mech = rec.datasets["simulated"].breakdown_j["mechanical"]
    # the breakdown's mechanical work is the stored-energy change (0.5 % of its size)
    assert abs(mech - (e[-1] - e[0])) < 0.005 * abs(e[-1] - e[0])


def test_read_run_file_gives_back_what_was_written(tmp_path, fast):
    from robots.energy.run_file import read_run_file

    path = tmp_path / "run.h5"
    write_run_file(fast, path, command="esig run")
    back = read_run_file(path)
    assert back["schema"] == RUN_FILE_SCHEMA and back["provenance"]["seed"] == 1
    assert back["results"] == json.loads(json.dumps(fast.to_json()))
    for name, d in fast.datasets.items():
        # bit-exact: HDF5 attributes hold float64
        assert back["datasets"][name]["energy_j"] == d.energy_j


@pytest.mark.parametrize(
    "damage, fragment",
    [
        (lambda f: f.attrs.__setitem__("schema", "esig.run/2"), "/.schema: 'esig.run/2'"),
        (lambda f: f.attrs.__setitem__("schema", "esig.library/1"), "/.schema: 'esig.library/1'"),
        (lambda f: f.attrs.__setitem__("results_json", "{oops"), "/.results_json: not JSON"),
        (lambda f: f.attrs.__delitem__("dataset_rules_json"), "/.dataset_rules_json: missing"),
        (lambda f: f["datasets/simulated"].attrs.__delitem__("energy_j"), "simulated.energy_j"),
        (
            lambda f: f["datasets/measured"].attrs.__setitem__("peak_power_w", np.nan),
            "/datasets/measured.peak_power_w: nan is not a finite number",
        ),
        (lambda f: f.__delitem__("datasets"), "/datasets: missing"),
    ],
)
def test_a_damaged_run_file_names_file_and_inner_path(tmp_path, fast, damage, fragment):
    from robots.energy.run_file import read_run_file
    from robots.errors import RunError

    path = tmp_path / "run.h5"
    write_run_file(fast, path)
    with h5py.File(path, "r+") as f:
        damage(f)
    with pytest.raises(RunError) as info:
        read_run_file(path)
    assert str(info.value).startswith(f"{path}: ") and fragment in str(info.value)


def test_a_file_that_is_not_hdf5_is_one_run_error(tmp_path):
    from robots.energy.run_file import read_run_file
    from robots.errors import RunError

    path = tmp_path / "run.h5"
    path.write_text("not hdf5")
    with pytest.raises(RunError, match=r"cannot open run file"):
        read_run_file(path)


def test_trajectory_tcp_arrays_are_all_given_or_all_none(fast):
    traj = fast.trajectory
    with pytest.raises(MotionError, match="all given or all None"):
        dataclasses.replace(traj, tcp_jerk=None)
    bare = dataclasses.replace(
        traj, tcp_position=None, tcp_velocity=None, tcp_acceleration=None, tcp_jerk=None
    )
    with pytest.raises(MotionError, match="plan or run file"):
        with h5py.File("unused.h5", "w", driver="core", backing_store=False) as f:
            bare.to_hdf5(f.create_group("trajectory"))
