"""Line files (stations/line/LINE_FILE.md): the assets load, and every bad field is one line
naming the file, the field and the value, exit code 2 from the CLI."""

from __future__ import annotations

import json

import pytest

from robots.assets import ASSETS_DIR
from stations.cli import main
from stations.errors import StationFileError
from stations.line.line import CLEANING_ID, CONVEYOR
from stations.line.line_file import load_line
from stations.model.montecarlo import simulate_station
from stations.optimize.cpsat import minimum_makespan_orders

B1 = ASSETS_DIR / "stations" / "b1.json"


def _line(**overrides) -> dict:
    data = {
        "schema": "esig.line/1",
        "name": "small",
        "aim_s": 40.0,
        "gamma": 0.99,
        "stations": [
            {
                "name": "S1",
                "station": str(B1),
                "setup_s": 6.0,
                "transport": {"dist": "normal", "mean": 0.0, "std": 0.25},
                "cleaning": {
                    "dist": "discrete",
                    "values": [0.0, 1.0, 2.5],
                    "probabilities": [0.9, 0.08, 0.02],
                },
            },
            {"name": "S2", "station": str(B1), "setup_s": 4.0},
        ],
        "buffers": [0],
    }
    data.update(overrides)
    return data


def _write(tmp_path, data) -> str:
    path = tmp_path / "line.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return str(path)


def test_line_view_adds_the_conveyor_before_every_robot(tmp_path):
    line = load_line(_write(tmp_path, _line()))
    view = line.stations[0].line_view(40.0, 0.999)
    assert view.robots[-1] == CONVEYOR
    b1 = line.stations[0].station
    firsts = {b1.operations[s[0]].id for s in b1.robot_sequences.values()}
    assert {(CLEANING_ID, f) for f in firsts} <= set(view.precedences)
    # X = makespan + set-up + transport + cleaning: the means add (the conveyor precedes
    # every robot, so it shifts the whole station). 2e5 cycles: the standard error of the
    # difference of two means is below 0.002 s; 0.01 s is five of them
    orders = minimum_makespan_orders(b1)
    bare = simulate_station(b1, orders, None, 200_000, 1).mean_s
    seen = simulate_station(view, orders, None, 200_000, 2).mean_s
    extra = 6.0 + 0.0 + (0.08 * 1.0 + 0.02 * 2.5)
    assert seen - bare == pytest.approx(extra, abs=0.01)


def test_assets_lines_load():
    for name in ("line_b.json",):
        line = load_line(ASSETS_DIR / "lines" / name)
        assert line.n_stations == 10 and line.aim_s == 97.0
        assert line.buffers == (0,) * 9


@pytest.mark.parametrize(
    ("change", "fragment"),
    [
        ({"aim_s": -1}, "aim_s: -1 s is not positive"),
        ({"gamma": 1.0}, "gamma: 1.0 is not a number in (0, 1)"),
        ({"buffers": []}, "buffers: 0 given for 2 stations (need 1"),
        ({"buffers": [-1]}, "buffers[0]: -1 is not an integer >= 0"),
        ({"colour": "red"}, "colour: unknown field"),
        ({"schema": "esig.line/9"}, "schema: 'esig.line/9' is not 'esig.line/1'"),
        ({"stations": []}, "stations: empty"),
        (
            {"outer": {"probability": 2, "excess": {"dist": "normal", "mean": 1, "std": 1}}},
            "outer.probability: 2 is not a number in [0, 1]",
        ),
    ],
)
def test_bad_top_level_fields(tmp_path, change, fragment):
    path = _write(tmp_path, _line(**change))
    with pytest.raises(StationFileError, match="line.json") as e:
        load_line(path)
    assert fragment in str(e.value)


@pytest.mark.parametrize(
    ("field", "value", "fragment"),
    [
        (
            "cleaning",
            {"dist": "discrete", "values": [0, 1], "probabilities": [0.5, 0.4]},
            "stations[0].cleaning.probabilities: sum 0.9 (need 1)",
        ),
        ("transport", {"dist": "gamma"}, "stations[0].transport.dist: 'gamma' is not one of"),
        ("setup_s", -2, "stations[0].setup_s: -2 is not a finite number >= 0"),
        ("station", "missing.json", "missing.json: cannot read (file not found)"),
        ("library", "lib.h5", "stations[0].library: given for"),
        ("speed", 3, "stations[0].speed: unknown field"),
        ("station", str(ASSETS_DIR / "stations" / "station_a"), "stations[0].library: missing"),
    ],
)
def test_bad_station_fields(tmp_path, field, value, fragment):
    data = _line()
    data["stations"][0][field] = value
    path = _write(tmp_path, data)
    with pytest.raises(StationFileError) as e:
        load_line(path)
    assert fragment in str(e.value)
    assert "\n" not in str(e.value)
    assert str(e.value).count("line.json") == 1  # one prefix, not the reader's twice


def test_cli_bad_line_file_is_one_line_exit_2(tmp_path, capsys):
    data = _line()
    data["stations"][1]["name"] = "S1"
    path = _write(tmp_path, data)
    assert main(["line", "optimize", path]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "stations: name 'S1' is used twice" in err[0]


def test_cli_line_optimize_json(tmp_path, capsys):
    path = _write(tmp_path, _line())
    assert main(["line", "optimize", path, "--cycles", "2000", "--policy", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["policies"]) >= {"default_p0", "optimised_p0", "optimised_p1", "optimised_p2"}
    assert out["line_gamma_bound"] >= 0.99 - 1e-12
    assert out["deadline_s"] >= 40.0  # policy 2 never lowers t_d below t_aim
    assert out["provenance"]["command"] == "esig line optimize"
