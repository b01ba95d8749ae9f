"""The committed Station A and Station B folders are what their generators write, byte for
byte: Station A was regenerated for issue 12 while Station B keeps the cell it was derived
from (scripts/make_station_b.py, BASE_PLANS), and its sweep (station_b.json, B1-B3, line_b)
stays valid only while its modules stay the same."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from robots.assets import ASSETS_DIR

SCRIPTS = Path(__file__).resolve().parents[3] / "scripts"
STATIONS = ASSETS_DIR / "stations"


@pytest.mark.parametrize(
    ("script", "flags", "folder"),
    [
        ("make_station_a.py", [], "station_a"),
        ("make_station_a.py", ["--signals"], "station_a_signals"),
        ("make_station_b.py", [], "station_b"),
    ],
)
def test_generator_rewrites_the_committed_folder(tmp_path, script, flags, folder):
    out = tmp_path / folder
    # the generator also checks every robtarget with the IK and exits non-zero if one fails
    subprocess.run(
        [sys.executable, str(SCRIPTS / script), *flags, "--out", str(out)],
        check=True,
        capture_output=True,
    )
    committed = STATIONS / folder
    names = sorted(p.name for p in committed.iterdir() if p.is_file())
    assert sorted(p.name for p in out.iterdir()) == names
    for name in names:
        assert (out / name).read_bytes() == (committed / name).read_bytes(), name
