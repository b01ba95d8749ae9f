"""``esig online`` and ``esig experiment paper-d`` through stations.cli.main."""

from __future__ import annotations

import json

import numpy as np
import pytest

from stations.cli import main
from stations.formats.station_file import load_station, save_station
from stations.model.montecarlo import simulate_station
from stations.online.controller import OnlineTimer, default_zone_orders
from tests.stations.online.stations import two_robot_station


@pytest.fixture(scope="module")
def station_path(tmp_path_factory):
    return save_station(two_robot_station(), tmp_path_factory.mktemp("online") / "two.json")


def test_offline_json_matches_an_independent_monte_carlo(station_path, capsys):
    assert main(["online", str(station_path), "--cycles", "2000", "--seed", "4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    station = load_station(station_path)
    # n_opt = 1 runs the t = 0 plan in every cycle: its energy, and its deadline misses are
    # those of Paper B's Monte Carlo of that plan with the same seed (same draws, exactly).
    timer = OnlineTimer(station, station.gamma)
    plan = dict(zip(station.operation_ids, timer.initial_solution.durations_s, strict=True))
    mc = simulate_station(station, default_zone_orders(station), plan, 2000, 4)
    assert out["energy_j"] == pytest.approx(timer.initial_solution.energy_j, rel=1e-12)
    assert out["deadline_misses"] == int(np.count_nonzero(mc.makespan_s > station.deadline_s))
    assert out["p_meet_lower"] <= out["p_meet"] <= out["p_meet_upper"]
    assert out["relative_energy"] == pytest.approx(out["energy_j"] / station.energy_j({}))
    assert out["provenance"]["seed"] == 4


def test_online_text_output(station_path, capsys):
    assert main(["online", str(station_path), "--n-opt", "2", "--cycles", "20"]) == 0
    text = capsys.readouterr().out
    assert "re-solves: 1.0 per cycle" in text and "deadline met in" in text


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--cycles", "0"], "--cycles: 0"),
        (["--n-opt", "0"], "--n-opt: 0"),
        (["--gamma", "1.5"], "--gamma: 1.5"),
        (["--budget", "-1"], "--budget: -1"),
    ],
)
def test_bad_options_exit_2_with_one_line(station_path, capsys, args, needle):
    assert main(["online", str(station_path), *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err


def test_missing_station_file_exits_2(tmp_path, capsys):
    assert main(["online", str(tmp_path / "none.json")]) == 2
    assert "none.json" in capsys.readouterr().err


def test_experiment_paper_d_writes_report_and_plots(station_path, tmp_path, capsys):
    out = tmp_path / "d"
    args = ["experiment", "paper-d", "-o", str(out), "--stations", str(station_path)]
    args += ["--cycles", "30", "--n-opt", "1", "2", "completion", "--gammas", "0.9"]
    args += ["--variance-scales", "0", "1", "--workers", "1"]
    assert main(args) == 0
    report = json.loads((out / "report.json").read_text())
    assert [r["n_opt"] for r in report["runs"]] == [1, 2, None]
    for r in report["runs"]:
        for key in ("relative_energy", "p_meet", "p_meet_lower", "makespan_variance_s2", "cycles"):
            assert key in r
        assert r["cycles"] == 30
    # With every variance scaled to 0 nothing is learnt online: the gain is 0 up to the
    # 1 ms Clark floor's drift of the plan (test_controller: ≤ 1 ms on ~1 s moves, < 0.1 %).
    scan = {s["variance_scale"]: s["online_gain"] for s in report["variance_scan"]}
    assert abs(scan[0.0]) < 1e-3
    assert "provenance" in report
    for png in ("energy_probability.png", "gain_variance.png", "makespan_variance.png"):
        assert (out / png).stat().st_size > 1000


def test_experiment_paper_d_bad_n_opt_exits_2(tmp_path, capsys):
    args = ["experiment", "paper-d", "-o", str(tmp_path / "x"), "--n-opt", "zero"]
    assert main(args) == 2
    assert "--n-opt: 'zero'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()  # no partial output
