"""Hostile JSON: every reader of a station file or a station description gives one
StationFileError naming the file (and line, column or field), never a decoder's traceback."""

from __future__ import annotations

import json
import re
import shutil

import pytest

from robots.assets import ASSETS_DIR
from stations.errors import StationFileError
from stations.formats.json_file import MAX_JSON_DEPTH, read_json
from stations.formats.station_file import load_station
from stations.rapid_io.description import load_station_description


def write(tmp_path, data: bytes, name: str = "s.json"):
    path = tmp_path / name
    path.write_bytes(data)
    return path


def nested(depth: int) -> str:
    return "[" * depth + "]" * depth


def test_nesting_is_bounded_exactly_at_the_limit(tmp_path):
    assert read_json(write(tmp_path, nested(MAX_JSON_DEPTH).encode())) is not None
    path = write(tmp_path, nested(MAX_JSON_DEPTH + 1).encode())
    message = f"{path}:1:{MAX_JSON_DEPTH + 1}: JSON nested deeper than {MAX_JSON_DEPTH} levels"
    with pytest.raises(StationFileError, match=re.escape(message)):
        read_json(path)


def test_a_million_brackets_is_an_error_not_a_recursion_error(tmp_path):
    with pytest.raises(StationFileError, match="nested deeper"):
        load_station(write(tmp_path, nested(1_000_000).encode()))


def test_brackets_and_escaped_quotes_inside_strings_do_not_count(tmp_path):
    text = json.dumps({"name": '[[[[ \\" {{{{' * 40, "x": [[1]]})
    assert read_json(write(tmp_path, text.encode()))["x"] == [[1]]


@pytest.mark.parametrize(
    "data, fragment",
    [
        (b'{"name": "Schwei\xdf"}', r": byte 16 \(0xdf\) is not UTF-8"),
        ('{"a": 1}'.encode("utf-16"), "is UTF-16"),
        (b'{"deadline_s": NaN}', "NaN is not a JSON number"),
        (b'{"deadline_s": -Infinity}', "-Infinity is not a JSON number"),
        (b'{"ops": [{"d": 1e400}]}', r"ops\[0\]\.d: number beyond the float range"),
        (b'{"a": 1,}', r":1:9: invalid JSON"),
    ],
)
def test_bad_bytes_and_non_json_numbers_name_the_file(tmp_path, data, fragment):
    path = write(tmp_path, data)
    with pytest.raises(StationFileError, match=rf"^{re.escape(str(path))}.*{fragment}"):
        read_json(path)


def test_a_utf8_byte_order_mark_is_accepted(tmp_path):
    assert read_json(write(tmp_path, b"\xef\xbb\xbf" + b'{"a": 1}')) == {"a": 1}


def test_an_unknown_robot_model_names_the_file_and_the_field(tmp_path):
    folder = tmp_path / "station"
    shutil.copytree(ASSETS_DIR / "stations" / "station_a", folder)
    description = json.loads((folder / "station.json").read_text())
    description["robots"][2]["model"] = "irb9999"
    (folder / "station.json").write_text(json.dumps(description))
    with pytest.raises(StationFileError) as info:
        load_station_description(folder)
    assert str(info.value).startswith(f"{folder / 'station.json'}: robots[2].model = 'irb9999'")
    assert "registered: " in str(info.value) and "irb6640" in str(info.value)
