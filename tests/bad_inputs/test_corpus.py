"""Every case of the bad-input corpus through the real CLI: exit code 2, exactly one line on
stderr naming the problem, no traceback, no file left behind, every input byte-identical."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from stations.cli import main
from tests.bad_inputs.corpus import CASES, SUBPROCESS_SAMPLE, Case

BY_ID = {case.id: case for case in CASES}


def test_the_corpus_is_large_and_its_ids_unique():
    assert len(CASES) >= 60
    assert len(BY_ID) == len(CASES)
    assert set(SUBPROCESS_SAMPLE) <= set(BY_ID)


def make_files(case: Case, folder: Path) -> None:
    for name, content in case.files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if callable(content):
            content(folder)
        elif isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8", newline="")


def snapshot(folder: Path) -> dict[str, bytes | str]:
    """Every entry under ``folder``: a file's bytes, a link's target, a folder's mark."""
    out: dict[str, bytes | str] = {}
    for path in sorted(folder.rglob("*")):
        key = str(path.relative_to(folder))
        if path.is_symlink():
            out[key] = "-> " + os.readlink(path)
        elif path.is_dir():
            out[key] = "<dir>"
        else:
            out[key] = path.read_bytes()
    return out


def check_outcome(case: Case, code: int, stderr: str, before: dict, after: dict) -> None:
    lines = stderr.splitlines()
    assert code == 2, f"exit {code}, stderr: {stderr[-2000:]}"
    assert "Traceback" not in stderr
    assert len(lines) == 1, f"{len(lines)} stderr lines: {stderr[-2000:]}"
    assert lines[0].startswith("esig"), lines[0]
    assert case.fragment in lines[0], lines[0]
    # nothing written, nothing left behind (temporaries, journals, folders), inputs intact
    assert after == before


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_in_process(case, tmp_path, monkeypatch, capsys):
    make_files(case, tmp_path)
    before = snapshot(tmp_path)
    monkeypatch.chdir(tmp_path)
    try:
        code = main(list(case.argv))
    except SystemExit as e:  # argparse's own errors
        code = e.code
    captured = capsys.readouterr()
    check_outcome(case, code, captured.err, before, snapshot(tmp_path))


@pytest.mark.parametrize("case_id", SUBPROCESS_SAMPLE)
def test_bad_input_as_a_subprocess(case_id, tmp_path):
    case = BY_ID[case_id]
    make_files(case, tmp_path)
    before = snapshot(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-m", "stations", *case.argv],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).parents[2])},
    )
    check_outcome(case, proc.returncode, proc.stderr, before, snapshot(tmp_path))
