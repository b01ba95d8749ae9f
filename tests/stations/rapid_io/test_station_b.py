"""Station B (scripts/make_station_b.py): the modules parse, and it has less slack than
Station A (thesis Fig. 4.5 against Fig. 4.1), measured on the controllers' interlock schedule
of the moves as programmed."""

from __future__ import annotations

import json

import pytest

from robots.assets import ASSETS_DIR
from stations.formats.station_file import load_station
from stations.model.montecarlo import simulate_station
from stations.model.schedule import evaluate_schedule
from stations.optimize.cpsat import minimum_makespan_orders
from stations.rapid_io.build import load_rapid_station, parse_robot_programs
from stations.rapid_io.description import load_station_description
from stations.rapid_io.interlock import first_come_first_served

STATIONS = ASSETS_DIR / "stations"


def load_json(path):
    return json.loads(path.read_text(encoding="utf-8"))


def test_station_b_modules_parse_into_four_robots():
    robots = parse_robot_programs(load_station_description(STATIONS / "station_b"))
    assert [r.robot for r in robots] == ["R1", "R2", "R3", "R4"]


def _robot_ends(name: str) -> tuple[float, dict[str, float]]:
    station = load_rapid_station(STATIONS / name).station
    schedule = first_come_first_served(station)
    ends = {
        r: schedule.completions_s[station.operations[seq[-1]].id]
        for r, seq in station.robot_sequences.items()
    }
    return schedule.makespan_s, ends


@pytest.mark.slow  # plans every move of both stations on the robot model: minutes
def test_station_b_has_less_slack_than_station_a():
    make_a, ends_a = _robot_ends("station_a")
    make_b, ends_b = _robot_ends("station_b")
    slack_a = sum(make_a - e for e in ends_a.values())
    slack_b = sum(make_b - e for e in ends_b.values())
    # the design (make_station_b.py): every robot of B ends within 2 s of its makespan
    # (0.62 s at most with the MoveL grid law), while two of Station A's end long before
    # (make_station_a.py, regenerated for issue 12: R3 and R4 17.2 and 21.4 s early; the
    # cell B was derived from: 7.8 and 11.7 s); 5 s is eight times B's largest
    assert max(make_b - e for e in ends_b.values()) < 2.0
    assert sorted(make_a - e for e in ends_a.values())[-2] > 5.0
    assert slack_b < 0.2 * slack_a


# --- the station files made from Station B's signature library -----------------------------

WELD_LOW_S, WELD_HIGH_S = 1.25, 1.55  # thesis §4.2: E_i ~ U(1.25, 1.55) s


def _file(name: str):
    return load_station(STATIONS / f"{name}.json")


def _ends_at_fastest(station) -> dict[str, float]:
    """Each robot's end with every d_i = d̲_i, welds at their mean (Fig. 4.5's schedule)."""
    sched = evaluate_schedule(station, {}, minimum_makespan_orders(station), deadline_s=None)
    return {
        r: max(sched.completions_s[station.operations[k].id] for k in seq)
        for r, seq in station.robot_sequences.items()
    }


def test_station_b_file_has_a_signature_on_every_move_and_its_weld_spread():
    st = _file("station_b")
    moves = [op for op in st.operations if op.kind == "move"]
    welds = [op for op in st.operations if op.kind == "process"]
    # 52 move segments and 48 welds: the welds of README.md's table (12 + 12 + 11 + 13)
    assert (len(moves), len(welds)) == (52, 48)
    for op in moves:
        sig = op.signature
        assert sig is not None and sig.d_min_s == pytest.approx(op.d_min_s, abs=1e-9)
        assert sig.energy_j(op.d_min_s) > 0  # a move costs energy
    for op in welds:
        assert op.stochastic.mean == pytest.approx(0.0, abs=1e-12)  # spread centred on d
        assert op.stochastic.variance == pytest.approx(0.3**2 / 12, rel=1e-12)  # 0.3 s wide


@pytest.mark.parametrize("k", [1, 2, 3])
def test_paper_b_stations_keep_station_b_s_moves_and_leave_out_free_welds(k):
    base, st = _file("station_b"), _file(f"station_b{k}")
    base_moves = {op.id: op for op in base.operations if op.kind == "move"}
    moves = {op.id: op for op in st.operations if op.kind == "move"}
    assert moves.keys() == base_moves.keys()
    for op_id, op in moves.items():  # the swept signatures, unchanged
        assert op.signature.psi == base_moves[op_id].signature.psi
        assert op.signature.d_max_s == base_moves[op_id].signature.d_max_s
    welds = [op for op in st.operations if op.kind == "process"]
    for op in welds:
        assert op.d_min_s == 0.0
        assert (op.stochastic.low_s, op.stochastic.high_s) == (WELD_LOW_S, WELD_HIGH_S)
    kept = {op.id for op in welds}
    dropped = [op for op in base.operations if op.kind == "process" and op.id not in kept]
    assert all(not op.zones for op in dropped)  # the zones' blocks are untouched
    # the robots ranked by when they end in Station B skip the recorded number of welds
    ends = _ends_at_fastest(base)
    ranked = sorted(base.robots, key=lambda r: -ends[r])
    skipped = load_json(STATIONS / f"station_b{k}.json")["provenance"]["skipped_welds_by_rank"]
    for robot, n in zip(ranked, skipped, strict=True):
        assert sum(op.robot == robot for op in dropped) == n


def test_paper_b_stations_meet_t_d0_995_percent_and_gain_slack_b1_to_b3():
    slack = []
    for k in (1, 2, 3):
        st = _file(f"station_b{k}")
        res = simulate_station(st, minimum_makespan_orders(st), None, 100_000, 11)
        # t_d,0 is the 99.5 % quantile (seed 0): an independent run of 1e5 cycles meets it
        # within 4 binomial standard errors (3e-4 each) plus the rounding of t_d,0 to 1 ms
        p = float((res.makespan_s <= st.deadline_s).mean())
        assert abs(p - 0.995) <= 4 * (0.995 * 0.005 / 1e5) ** 0.5 + 1e-3
        ends = _ends_at_fastest(st)
        slack.append(sum(max(ends.values()) - e for e in ends.values()))
    assert slack[0] < slack[1] < slack[2]  # the designed order: B3 has the most slack
