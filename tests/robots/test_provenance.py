"""atomic_output leaves no partial file; the temporaries of killed writers can be removed."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from robots.provenance import atomic_output, remove_stale_temporaries


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid  # reaped: no process has it (until the kernel reuses it, which takes long)


def test_failed_write_leaves_the_file_as_it_was(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("old")
    with pytest.raises(RuntimeError), atomic_output(path) as tmp:
        tmp.write_text("half")
        raise RuntimeError
    assert path.read_text() == "old" and list(tmp_path.iterdir()) == [path]


def test_only_temporaries_of_dead_writers_are_removed(tmp_path):
    # names as atomic_output makes them, checked against it once
    with atomic_output(tmp_path / "lib.h5") as tmp:
        assert tmp.name == f".lib.h5.{os.getpid()}.tmp"
        tmp.write_text("x")
    dead, alive = _dead_pid(), os.getpid()
    stale = tmp_path / f".lib.h5.{dead}.tmp"
    live = tmp_path / f".lib.h5.{alive}.tmp"
    other = tmp_path / f".other.json.{dead}.tmp"
    for p in (stale, live, other):
        p.write_text("x")
    assert remove_stale_temporaries(tmp_path, "lib.h5") == [stale]
    assert live.exists() and other.exists() and (tmp_path / "lib.h5").exists()
    assert remove_stale_temporaries(tmp_path) == [other]
    assert live.exists()


def test_an_output_that_is_an_input_in_any_spelling_is_refused(tmp_path, monkeypatch):
    from robots.errors import OutputError
    from robots.provenance import check_outputs

    monkeypatch.chdir(tmp_path)
    source = tmp_path / "m.mod"
    source.write_text("MODULE m\nENDMODULE\n")
    (tmp_path / "link.mod").symlink_to(source)
    os.link(source, tmp_path / "hard.mod")
    (tmp_path / "sub").mkdir()
    for spelling in ["m.mod", "./m.mod", "sub/../m.mod", str(source), "link.mod", "hard.mod"]:
        with pytest.raises(OutputError, match=rf"^-o {re.escape(spelling)}: is the input"):
            check_outputs([("-o", spelling)], ["m.mod"])
    # an input folder stands for its files
    with pytest.raises(OutputError, match="is the input"):
        check_outputs([("--gantt", "m.mod")], [tmp_path])
    # two outputs on one file
    with pytest.raises(OutputError, match="is also the -o output"):
        check_outputs([("-o", "a.h5"), ("--json-out", "./a.h5")], [])
    check_outputs([("-o", "new.h5"), ("--plot", None)], ["m.mod"])  # a fresh name is fine
    assert source.read_text() == "MODULE m\nENDMODULE\n"


def test_unwritable_outputs_are_named_by_the_path_given(tmp_path):
    from robots.errors import OutputError

    given = str(tmp_path / "no_such_folder" / "run.h5")
    with pytest.raises(OutputError, match=rf"^output {re.escape(given)}: folder .* does not exist"):
        with atomic_output(given) as tmp:
            tmp.write_text("x")
    with pytest.raises(OutputError, match="is a folder"), atomic_output(tmp_path) as tmp:
        tmp.write_text("x")
    assert list(tmp_path.iterdir()) == []
