"""Batch generation: workers, journal and resume after SIGKILL, Dask, the CLI."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from sigfit import SignatureLibrary, SweepError, SyntheticEvaluator
from sigfit.batch import run_batch
from tests.sigfit.programs import spot_program

ROOT = Path(__file__).parents[2]
PROGRAMS = (spot_program("Ta", n_welds=2, seed=1), spot_program("Tb", n_welds=3, seed=2))
PARAMS = ("v_tcp", "acc")


def _batch(output, **kw):
    return run_batch(
        PROGRAMS,
        kw.pop("evaluator", SyntheticEvaluator()),
        output,
        parameters=PARAMS,
        n_points=8,
        seed=11,
        progress=None,
        **kw,
    )


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> SignatureLibrary:
    """The uninterrupted, in-process run every other way of running must reproduce."""
    out = tmp_path_factory.mktemp("ref") / "lib.h5"
    result = _batch(out, workers=1)
    assert result.n_units == 2 * (3 + 4) and result.n_resumed == 0  # 2 parameters × ops
    assert not Path(f"{out}.partial").exists()  # the journal is gone after success
    return SignatureLibrary.load(out)


def test_process_pool_equals_in_process(reference, tmp_path):
    result = _batch(tmp_path / "lib.h5", workers=2)
    assert result.library == reference
    assert SignatureLibrary.load(tmp_path / "lib.h5") == reference


def test_contexts_are_the_evaluators_own(tmp_path):
    """BatchResult.contexts: by operation id, what ``evaluator.prepare`` gives for each
    program (computed independently here), in-process and from the pool alike."""
    from sigfit import operations

    ev = SyntheticEvaluator()
    expected = {}
    for prog in PROGRAMS:
        ops = operations(prog)
        expected.update(zip((o.operation_id for o in ops), ev.prepare(prog, ops), strict=True))
    for workers in (1, 2):
        result = _batch(tmp_path / f"lib{workers}.h5", workers=workers)
        assert result.contexts.keys() == expected.keys()
        for k, c in expected.items():
            got = result.contexts[k]  # the synthetic context: a tuple of arrays
            assert len(got) == len(c) and all(map(np.array_equal, got, c))


def test_killed_and_resumed_equals_uninterrupted(reference, tmp_path):
    out = tmp_path / "lib.h5"
    # A separate process runs the batch slowly (30 ms per point) on a pool of 2 workers and is
    # SIGKILLed once some units are journaled: no handler, no cleanup can run.
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(ROOT)!r})
        from sigfit import SyntheticEvaluator
        from tests.sigfit.test_batch import _batch
        _batch({str(out)!r}, workers=2, evaluator=SyntheticEvaluator(point_delay_s=0.03))
    """)
    proc = subprocess.Popen([sys.executable, "-c", script])
    journal = Path(f"{out}.partial")
    deadline = time.monotonic() + 120.0
    try:
        while len(list(journal.glob("*/*.json"))) < 3:
            assert proc.poll() is None, "the batch ended before it could be killed"
            assert time.monotonic() < deadline, "no journal entries appeared"
            time.sleep(0.02)
        children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children")
        workers = [int(x) for x in children.read_text().split()] if children.exists() else []
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not out.exists()  # nothing half-written where the library goes
    # The orphaned pool workers notice and leave (their watchdog polls once a second).
    deadline = time.monotonic() + 15.0
    while any(Path(f"/proc/{w}").exists() and "Z" not in _state(w) for w in workers):
        assert time.monotonic() < deadline, f"pool workers {workers} outlived their parent"
        time.sleep(0.1)
    n_journaled = len(list(journal.glob("*/*.json")))

    result = _batch(out, workers=2)
    assert result.n_resumed >= n_journaled >= 3 and result.n_computed == 14 - result.n_resumed
    assert result.library == reference
    assert SignatureLibrary.load(out) == reference
    assert not journal.exists()


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return "Z"


class _Interrupting(SyntheticEvaluator):
    """The synthetic robot, but the batch is interrupted after ``limit`` sweep points."""

    def __init__(self, limit: int):
        super().__init__()
        object.__setattr__(self, "_left", limit)

    def run(self, planned, seed):
        if self._left <= 0:
            raise KeyboardInterrupt
        object.__setattr__(self, "_left", self._left - 1)
        return super().run(planned, seed)


def test_changed_arguments_do_not_mix(tmp_path):
    out = tmp_path / "lib.h5"
    # an interrupted run with seed 11 leaves its finished units in the journal ...
    with pytest.raises(KeyboardInterrupt):
        _batch(out, workers=1, evaluator=_Interrupting(limit=20))
    assert not out.exists()
    left = sorted(Path(f"{out}.partial").rglob("*.json"))
    assert left, "the interrupted run journaled nothing: the test would be vacuous"
    # ... which a run with another seed must neither use nor remove ...
    other = run_batch(
        PROGRAMS,
        SyntheticEvaluator(),
        out,
        parameters=PARAMS,
        n_points=8,
        seed=12,
        progress=None,
        workers=1,
    )
    assert other.n_resumed == 0
    assert all(f.exists() for f in left)
    # ... and the same arguments as the interrupted run take up again
    resumed = _batch(out, workers=1)
    assert resumed.n_resumed == len(left)


def test_seeds_do_not_depend_on_execution_order(reference, tmp_path):
    # Reversed program order: same units, same seeds, same numbers.
    result = run_batch(
        PROGRAMS[::-1],
        SyntheticEvaluator(),
        tmp_path / "lib.h5",
        parameters=PARAMS[::-1],
        n_points=8,
        seed=11,
        progress=None,
        workers=1,
    )
    for sig in reference:
        other = result.library.get(sig.robot, sig.operation_id, sig.parameter)
        assert other.psi == sig.psi and other.sweep.to_dict() == sig.sweep.to_dict()


def test_dask_local_cluster_equals_process_pool(reference, tmp_path):
    pytest.importorskip("distributed")
    result = _batch(tmp_path / "lib.h5", workers=1, scheduler="local", dask_processes=False)
    assert result.library == reference


def test_bad_batch_arguments(tmp_path):
    with pytest.raises(SweepError, match="allowed: v_tcp"):
        run_batch(PROGRAMS, SyntheticEvaluator(), tmp_path / "x.h5", parameters=("jerk",))
    with pytest.raises(SweepError, match="data set 'nominal'"):
        run_batch(PROGRAMS, SyntheticEvaluator(), tmp_path / "x.h5", dataset="nominal")
    with pytest.raises(SweepError, match="module Ta also in"):
        run_batch([PROGRAMS[0], PROGRAMS[0]], SyntheticEvaluator(), tmp_path / "x.h5")
    assert not (tmp_path / "x.h5").exists()
