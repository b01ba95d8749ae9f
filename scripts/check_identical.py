"""Digest every numeric output of esig's commands, to show that a refactor changes no number.

    python scripts/check_identical.py record digests.json    # before the change
    python scripts/check_identical.py compare digests.json   # after it: exit 1 on any difference

``check_identical.baseline.json`` was re-recorded on the regenerated Station A (issue 12,
branch X after commit 562cbb9) with ``python scripts/check_identical.py record
scripts/check_identical.baseline.json``: its artefacts include Station A's r1 and r4. It was
re-recorded again after the cabinet electronics and brakes moved off the DC link (commit
b22e9b0, merged with the regenerated Station A): exactly the artefacts that hold the
``measured`` data set differed (run r4, signatures r4, the demo's report), every plan and
the demo's ``simulated`` library stayed bit-identical. It was re-recorded again for the
sweep and grid-law speed work of the next stop (branch perf): the grid law's LPs hold only
the rows that bound each node's polygon (the same feasible set; plans move at round-off,
≤ 2.2e-8 relative in ``scripts/check_planner_identical.py``'s cases), and the sweep grids
take the scan's settings where they lie within half a step (the signatures' points move).
It was re-recorded again after the speed work of the stop after that (the grid law's first
jerk pass from the second-order LP's basis, Devex pricing and whole-LP passes: plans within
2.2e-8 relative; the vectorised TCP kinematics: TCP traces at round-off; the
Levenberg–Marquardt fit polish: ψ at the optimiser's tolerance): 6 of 15 artefacts stayed
bit-identical against the old baseline (among them the demo's written r4.mod and the plan
table), the others moved at those levels. It was re-recorded again after the next stop's
speed work (the jerk passes' row scaling and lazy rows: plans within 9.6e-8 relative, none
slower; the check's one-pass derivatives: round-off; the scan's aimed steps: the signatures'
points move; operations prepared as a chain from exact rest states: starts within 6.7e-10
rad): the same 6 of 15 artefacts stayed bit-identical against the old baseline, the others
moved at those levels. It was re-recorded again after the speed work of the stop after
that (the first jerk pass on guessed rows: plans within 1.3e-8 relative, a different vertex
among equal LP optima; the batched RNEA and TCP kinematics: torques and TCP traces at
round-off, energies within 8.5e-16 in isolation): the same 6 of 15 artefacts stayed
bit-identical against the old baseline, the demo's printed Table 4.1 and station rows
unchanged to their digits. The
first baseline (commit 5a17571, before the architecture moves) stopped matching when the
fidelity work (torque-limited motion, data-set rules, gear loss) changed the numbers on
purpose; before the next refactor, record a new baseline from the commit it starts at.

The commands run in a temporary folder with fixed seeds: ``esig plan`` (table, JSON, trajectory
HDF5), ``esig run`` (JSON, run file), ``esig signatures`` (library, JSON export), ``esig optimize``
(makespan on Station A, whose folder has no signature library; mean, normal and
complete on B1) and a one-robot ``esig demo``. Each
artefact is reduced to a SHA-256 of its content with the provenance entries that name the
machine or the moment (creation time, versions, paths) removed; every dataset's dtype, shape
and bytes count, and every other attribute, so "identical" means bit-identical numbers.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STATION_A = ROOT / "assets" / "stations" / "station_a"
B1 = ROOT / "assets" / "stations" / "b1.json"
# provenance entries that say where and when, not what: never part of the numbers. model_hash
# is a digest of the robot's data files including their "source" texts, which name code paths
# (the architecture moves rewrote those paths); the values themselves are in the numbers compared
VOLATILE = {
    "model_hash",
    "created_utc",
    "python",
    "esig_version",
    "command",
    "argv",
    "wall_time_s",
    "solve_time_s",
    "build_time_s",
    "time_s",
    "elapsed_s",
    "timings_s",
    "path",
    "output",
    "out",
}


#: absolute folders that appear in outputs (program paths, output files), replaced by a name so
#: that the digests do not depend on where the checkout or the temporary folder lies
_FOLDERS: dict[str, str] = {str(ROOT): "<root>"}
# a checkout on PYTHONPATH (how the baseline is recorded) names its own assets folder
for _folder in filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep)):
    _FOLDERS[str(Path(_folder).resolve())] = "<root>"


def _local(text: str) -> str:
    for folder, name in _FOLDERS.items():
        text = text.replace(folder, name)
    return text


def _strip(obj):
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in sorted(obj.items()) if k not in VOLATILE}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    if isinstance(obj, str):
        try:
            parsed = json.loads(obj)
        except ValueError:
            return _local(obj)
        return _strip(parsed) if isinstance(parsed, dict | list) else _local(obj)
    return obj


def _attr(value) -> bytes:
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, str):
        return json.dumps(_strip(value), sort_keys=True).encode()
    arr = np.asarray(value)
    return arr.dtype.str.encode() + repr(arr.shape).encode() + arr.tobytes()


def digest_hdf5(path: Path) -> str:
    h = hashlib.sha256()

    def visit(name: str, obj) -> None:
        h.update(name.encode())
        for key in sorted(obj.attrs):
            if key not in VOLATILE:
                h.update(key.encode() + _attr(obj.attrs[key]))
        if isinstance(obj, h5py.Dataset):
            data = obj[()]
            if isinstance(data, bytes | str):
                h.update(_attr(data))
            else:
                arr = np.asarray(data)
                if arr.dtype.kind in "OSU":
                    h.update(json.dumps(_strip([_decode(x) for x in arr.ravel()])).encode())
                else:
                    h.update(arr.dtype.str.encode() + repr(arr.shape).encode() + arr.tobytes())

    with h5py.File(path, "r") as f:
        for key in sorted(f.attrs):
            if key not in VOLATILE:
                h.update(key.encode() + _attr(f.attrs[key]))
        f.visititems(visit)
    return h.hexdigest()


def _decode(x):
    return x.decode() if isinstance(x, bytes) else x


def digest_json_text(text: str) -> str:
    return hashlib.sha256(json.dumps(_strip(json.loads(text)), sort_keys=True).encode()).hexdigest()


def digest_text(text: str) -> str:
    return hashlib.sha256(_local(text).encode()).hexdigest()


def _esig(args: list[str], cwd: Path) -> str:
    exe = Path(sys.executable).with_name("esig")
    r = subprocess.run([str(exe), *args], cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"esig {' '.join(args)} failed ({r.returncode}): {r.stderr.strip()}")
    return r.stdout


def digests() -> dict[str, str]:
    out: dict[str, str] = {}
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        _FOLDERS[str(d.resolve())] = "<tmp>"
        _FOLDERS[tmp] = "<tmp>"
        r1, r4 = STATION_A / "r1.mod", STATION_A / "r4.mod"
        out["plan r1 table"] = digest_text(_esig(["plan", str(r1)], d))
        out["plan r1 json"] = digest_json_text(_esig(["plan", str(r1), "--json", "-o", "t.h5"], d))
        out["plan r1 trajectory.h5"] = digest_hdf5(d / "t.h5")
        out["run r4 json"] = digest_json_text(
            _esig(["run", str(r4), "--seed", "0", "--json", "-o", "run.h5"], d)
        )
        out["run r4 run.h5"] = digest_hdf5(d / "run.h5")
        out["signatures r4 json"] = digest_json_text(
            _esig(
                [
                    "signatures",
                    str(r4),
                    "--robot",
                    "irb6640",
                    "--points",
                    "5",
                    "--workers",
                    "1",
                    "--quiet",
                    "--json",
                    "-o",
                    "lib.h5",
                ],
                d,
            )
        )
        out["signatures r4 lib.h5"] = digest_hdf5(d / "lib.h5")
        _esig(["signatures", "--export-json", "lib.h5", "lib.json"], d)
        out["signatures r4 export"] = digest_json_text((d / "lib.json").read_text())
        # Station A's folder has no library.h5 (the demo builds its own), so only the method
        # that needs no signature runs on it; B1 carries its signatures
        out["optimize station_a makespan"] = digest_json_text(
            _esig(["optimize", str(STATION_A), "--method", "makespan", "--json"], d)
        )
        for method in ("mean", "normal", "complete"):
            out[f"optimize b1 {method}"] = digest_json_text(
                _esig(["optimize", str(B1), "--method", method, "--mc", "20000", "--json"], d)
            )
        _esig(
            [
                "demo",
                "-o",
                "demo",
                "--robots",
                "R4",
                "--points",
                "4",
                "--workers",
                "1",
                "--no-plots",
            ],
            d,
        )
        out["demo R4 report.json"] = digest_json_text((d / "demo" / "report.json").read_text())
        out["demo R4 library.h5"] = digest_hdf5(d / "demo" / "library.h5")
        for mod in sorted((d / "demo" / "modules").glob("*.mod")):
            out[f"demo R4 {mod.name}"] = digest_text(mod.read_text())
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 2 or argv[0] not in ("record", "compare"):
        print(__doc__)
        return 2
    mode, path = argv[0], Path(argv[1])
    now = digests()
    if mode == "record":
        path.write_text(json.dumps(now, indent=1) + "\n")
        print(f"recorded {len(now)} digests in {path}")
        return 0
    before = json.loads(path.read_text())
    differ = [k for k in sorted(set(before) | set(now)) if before.get(k) != now.get(k)]
    for k in sorted(now):
        print(f"{'same' if k not in differ else 'DIFFERENT':9s} {k}")
    print(f"{len(now) - len(differ)} of {len(set(before) | set(now))} artefacts bit-identical")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
