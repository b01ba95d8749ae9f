"""Robot code out and the demo loop: written RAPID re-plans to the optimised durations."""

from __future__ import annotations

import json

import pytest

from robots.motion import plan_program
from robots.rapid import parse_file, parse_module
from robots.rapid.program import MoveInstruction
from sigfit.envelope import Envelope
from sigfit.operation import operations
from sigfit.pipeline import PipelineEvaluator
from sigfit.signature import Signature
from sigfit.sweep import sweep_operation
from stations.apps.demo import STATION_A, DemoSettings, run_demo
from stations.apps.demo_report import (
    MEASURED_MINUS_IDLE_LABEL,
    STATION_ROW_LABELS,
    format_report,
)
from stations.plots.gantt import EXTENSION_COLOUR
from stations.rapid_io.retime import retime_program
from tests.stations.plots.pixels import colour_column_coverage, colour_fraction


def _op_durations(program, traj):
    """Each move operation's planned duration in a whole-program plan (first move start to
    last move end; weld time 0)."""
    times = {p.index: (p.start_s, p.duration_s) for p in traj.instructions}
    out = {}
    for op in operations(program):
        moves = [
            i
            for i in op.instruction_indices
            if isinstance(program.instructions[i], MoveInstruction)
        ]
        s_last, d_last = times[moves[-1]]
        out[op.operation_id] = s_last + d_last - times[moves[0]][0]
    return out


@pytest.fixture(scope="module")
def r4():
    ev = PipelineEvaluator("irb6640", datasets=("simulated",))
    program = parse_file(STATION_A / "r4.mod", vmax_m_s=ev.robot.max_tcp_speed_m_s)
    ops = operations(program)
    return (
        ev,
        program,
        ops,
        dict(zip((o.operation_id for o in ops), ev.prepare(program, ops), strict=True)),
    )


def test_written_program_replans_to_the_optimised_durations(r4):
    ev, program, ops, ctx = r4
    # Three kinds of move operation (Station A's R4): the first one from home (via, entry,
    # approach, SpotL), the next spot of a location (op07 on the B-pillar: MoveL approach +
    # SpotL), and a change of location with retract, via, entry and approach (op01); each
    # signature is the envelope over v_tcp and AccSet acc, as the demo builds it.
    chosen = [ops[0], ops[7], ops[1]]
    signatures, targets = {}, {}
    for op, stretch in zip(chosen, (1.15, 1.4, 1.25), strict=True):
        sweeps = tuple(
            sweep_operation(op, ev, p, ctx[op.operation_id], n_points=5, span=1.8)
            for p in ("v_tcp", "acc")
        )
        ok = tuple(s for s in sweeps if s.status == "ok")
        env = Envelope(op.operation_id, "simulated", ok) if len(ok) > 1 else ok[0]
        sig = Signature.from_sweep(env, "irb6640")
        signatures[op.operation_id] = sig
        # Any duration inside the range: the refinement reaches it within 2 % or the
        # writer raises RetimeError (a step of the planner's duration), never a silent miss.
        targets[op.operation_id] = min(stretch * sig.d_min_s, sig.d_max_s)

    def plan(op, parameter, value):
        return ev.plan(op, ctx[op.operation_id], parameter, value).duration_s

    rp = retime_program("R4", program, targets, signatures, plan)
    assert {o.operation_id for o in rp.operations} == set(targets)
    written = parse_module(rp.text, "r4_opt.mod", vmax_m_s=ev.robot.max_tcp_speed_m_s)
    # Only speed data changed: same targets, same number of moves.
    assert len(written.moves) == len(program.moves)
    # A v_tcp value caps the operation's moves (Operation.with_parameter): no written speed
    # exceeds the programmed one, and a move programmed below every cap the writer chose
    # (the SpotL v100 approaches) keeps its speed data exactly.
    lowest_cap = min(
        (r.value for r in rp.operations if r.parameter == "v_tcp"), default=float("inf")
    )
    for new, old in zip(written.moves, program.moves, strict=True):
        assert new.target == old.target
        assert new.speed.v_tcp_m_s <= old.speed.v_tcp_m_s
        if old.speed.v_tcp_m_s < lowest_cap:
            assert new.speed == old.speed
    planned = _op_durations(written, plan_program(written, ev.robot, weld_time_s=0.0))
    original = _op_durations(program, plan_program(program, ev.robot, weld_time_s=0.0))
    for op_id, target in targets.items():
        # DURATION_TOLERANCE: the written module, planned again as a whole, within 2 % of d_i
        # (what speed data can reach on the planner's duration steps).
        assert planned[op_id] == pytest.approx(target, rel=0.02), op_id
        # And never longer than d_i beyond one planner sample (1 ms): the deadline holds.
        assert planned[op_id] <= target + 1e-3, op_id
    for op_id, d in original.items():
        if op_id not in targets:
            # Operations the optimiser left alone keep their duration to the sample (1 ms).
            assert planned[op_id] == pytest.approx(d, abs=1e-3), op_id


def _check_demo_output(report, out, robots):
    saved = json.loads((out / "report.json").read_text())
    assert saved == json.loads(json.dumps(report.to_json_dict()))
    # One more second of deadline never costs energy: the front's slope there is <= 0.
    assert saved["optimizer"]["deadline_slope_j_per_s"] <= 0.0
    assert saved["deadline_s"] == pytest.approx(report.deadline_s)
    for phase in ("before", "after"):
        for ds in ("simulated", "torque_based", "measured"):
            total = sum(saved["robots"][r][phase][ds]["energy_j"] for r in robots)
            # Exact: the station's energy is defined as the robots' sum.
            assert saved["station"][phase]["datasets"][ds]["energy_j"] == pytest.approx(total)
            # The summed peak is at most the sum of the robots' peaks (1 % for the 1 kHz
            # resampling of the 10 kHz measured trace) and at least the largest one (same).
            peaks = [saved["robots"][r][phase][ds]["peak_power_w"] for r in robots]
            station_peak = saved["station"][phase]["datasets"][ds]["peak_power_w"]
            assert 0.99 * max(peaks) <= station_peak <= 1.01 * sum(peaks)
    # Planned durations never exceed d_i, so the optimised station meets the deadline.
    assert saved["station"]["after"]["makespan_s"] <= saved["deadline_s"] + 1e-6
    assert saved["max_duration_error"] <= 0.02
    # The original programs run at d_min: no extension bars, only the legend swatch (< 0.5 %,
    # as in test_gantt; measured 0.0017 on one robot).
    assert colour_fraction(out / "gantt_before.png", EXTENSION_COLOUR) < 0.005
    # The optimised trace (tab:blue) is drawn over the whole cycle (measured 0.40 / 0.81 of
    # the columns). Colour tolerance 0.1: with the servo holding through welds the power trace
    # has long flat stretches, and a 1 px horizontal line between two pixel rows renders as two
    # rows blended with the grey original drawn under it; a legend swatch alone covers < 5 %.
    for name in ("power.png", "profile.png"):
        assert colour_column_coverage(out / name, "tab:blue", tol=0.1) > 0.25
    assert sorted(p.name for p in (out / "modules").iterdir()) == [
        f"{r.lower()}.mod" for r in robots
    ]
    text = format_report(report)
    assert "Table 4.1" in text
    _check_peak_cap(saved, text)
    # every station row names its data set, measured both with and without the idle use
    for label in (*STATION_ROW_LABELS.values(), MEASURED_MINUS_IDLE_LABEL):
        assert f"{label} energy (kJ)" in text, label
    st = saved["station"]
    for phase in ("before", "after"):
        # exact, as the energy: the station's measured − idle is the robots' sum
        total = sum(saved["robots"][r][phase]["measured"]["energy_minus_idle_j"] for r in robots)
        assert st[phase]["datasets"]["measured"]["energy_minus_idle_j"] == pytest.approx(total)
    # the comparison with the thesis's −12 % is on the torque-based set (L346–L352)
    tb = [st[p]["datasets"]["torque_based"]["energy_j"] for p in ("before", "after")]
    change = 100.0 * (tb[1] - tb[0]) / tb[0]
    assert f"station energy change, torque-based (DC): {change:.1f} % (thesis -12 %" in text


def _check_peak_cap(saved, text):
    """The cap at 80 % of the unoptimised summed simulated peak (stations/apps/demo_peak.py)."""
    cap = saved["peak_cap"]
    before_peak = saved["station"]["before"]["datasets"]["simulated"]["peak_power_w"]
    assert cap["unoptimised_peak_w"] == before_peak  # the same number, from the same runs
    assert cap["peak_cap_w"] == pytest.approx(0.8 * before_peak, rel=1e-15)
    assert "peak cap at 80 % of the unoptimised peak" in text
    applied = cap["applied_cap_w"]
    after = saved["station"]["after"]["datasets"]["simulated"]
    if cap["status"] == "met":  # the uncapped optimum's own runs are within the cap: costs 0
        assert after["peak_power_w"] <= cap["peak_cap_w"] == applied
        assert cap["peak_power_w"] == after["peak_power_w"]  # the same runs
        assert cap["energy_j"] == cap["uncapped_energy_j"] and cap["extra_energy_j"] == 0.0
        assert "costs nothing" in text
        return
    # otherwise the uncapped optimum's runs exceed the cap, and the capped one is solved and run
    assert after["peak_power_w"] > cap["peak_cap_w"]
    if cap["status"] == "infeasible":  # 80 % unreachable: capped at the least bound instead
        assert cap["least_bound_w"] > cap["peak_cap_w"]
        assert applied == pytest.approx(cap["least_bound_w"] * (1 + 1e-4), rel=1e-15)
    else:
        assert applied == cap["peak_cap_w"]
    # the capped problem is the uncapped one with more constraints: never cheaper (BONMIN's
    # relative gap 1e-6 on the uncapped optimum)
    assert cap["energy_j"] >= cap["uncapped_energy_j"] * (1 - 1e-6)
    if cap["status"] == "cuts":  # met by re-simulation: the loop's own stopping test
        assert cap["cuts"] and cap["peak_power_w"] <= cap["peak_cap_w"]
        assert "met by re-simulation" in text
        return
    assert cap["modelled_peak_w"] <= applied
    # the written programs re-simulated: the peak of the summed simulated traces
    assert cap["peak_power_w"] is not None
    assert cap["peak_power_w"] <= applied


def test_one_robot_demo_end_to_end(tmp_path):
    # The whole loop on R4 alone (its own cycle is the deadline: no slack, nothing may get
    # slower, and the written module must then re-plan to the programmed durations).
    report = run_demo(
        DemoSettings(out_dir=tmp_path, robots=("R4",), n_points=4, workers=2),
        progress=lambda s: None,
    )
    _check_demo_output(report, tmp_path, ("R4",))


@pytest.mark.slow
def test_reduced_demo_end_to_end(tmp_path):
    # Two robots of Station A sharing zone Z2 (R3, R4), with slack to spend.
    report = run_demo(
        DemoSettings(out_dir=tmp_path, robots=("R3", "R4"), n_points=5, workers=2),
        progress=lambda s: None,
    )
    _check_demo_output(report, tmp_path, ("R3", "R4"))


class _AccSignature:
    """A stand-in acc signature: the operation lasts 1 s at 100 % and 100/acc s below."""

    parameter = "acc"
    d_min_s = 1.0
    d_max_s = 5.0

    def setting_for_duration(self, d, parameters=None):
        return "acc", 100.0 / d


def test_acc_signature_is_written_as_accset_around_the_operation():
    from robots.rapid.program import AccSet
    from tests.stations.rapid_examples import TWO_ROBOTS as DATA

    program = parse_file(DATA / "ra.mod")
    op = operations(program)[1]  # MoveL a4 (fly-by), ReleaseZone Z1, MoveL a5 (fine)
    rp = retime_program(
        "A",
        program,
        {op.operation_id: 2.0},
        {op.operation_id: _AccSignature()},
        lambda o, p, v: 100.0 / v,
    )  # exact model: no refinement needed
    assert rp.operations[0].value == pytest.approx(50.0)
    written = parse_module(rp.text, "ra_opt.mod")
    kinds = [
        type(i).__name__ if not isinstance(i, MoveInstruction) else i.target.name
        for i in written.instructions
    ]
    # AccSet 50 % before the operation's first move, back to 100 % after its last.
    k = kinds.index("a4")
    assert kinds[k - 1] == "AccSet" and kinds[k + 3] == "AccSet", kinds
    before, after = written.instructions[k - 1], written.instructions[k + 3]
    assert isinstance(before, AccSet) and before.acc_percent == pytest.approx(50.0)
    assert isinstance(after, AccSet) and after.acc_percent == pytest.approx(100.0)
    assert kinds[k + 2] == "a5"
