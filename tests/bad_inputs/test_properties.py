"""Property tests: random and mutated RAPID modules, station files and libraries give a result
or one line of esig's own error types, never anything else; a sample goes through the CLI."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from robots.errors import RapidError
from robots.rapid import parse_module
from robots.rapid.evaluator import MAX_INSTRUCTION_TIME_S
from sigfit import (
    LibraryError,
    Signature,
    SignatureLibrary,
    SyntheticEvaluator,
    operations,
    sweep_operation,
)
from stations.errors import StationsError
from stations.formats.json_file import loads
from stations.formats.station_file import station_from_dict
from tests.bad_inputs.corpus import GOOD_RAPID, station
from tests.bad_inputs.properties import PROFILES, assert_one_line, run_with_profile
from tests.sigfit.programs import spot_program

# -- RAPID ------------------------------------------------------------------------------------

# Characters that matter to the tokenizer: digits, exponents, operators, brackets, quotes,
# comments, every line ending, NUL, a BOM and a non-ASCII letter.
RAPID_ALPHABET = st.sampled_from(list('0123456789eE.+-*/()[]{},;:=<>!"\\ \t\n\r\x00\ufeffäxDIVMOD'))


@st.composite
def mutated_module(draw) -> str:
    """GOOD_RAPID with a few characters inserted, deleted or replaced."""
    text = GOOD_RAPID
    for _ in range(draw(st.integers(1, 6))):
        i = draw(st.integers(0, len(text)))
        action = draw(st.sampled_from(["insert", "delete", "replace"]))
        piece = "".join(draw(st.lists(RAPID_ALPHABET, min_size=1, max_size=8)))
        if action == "insert":
            text = text[:i] + piece + text[i:]
        elif action == "delete":
            text = text[:i] + text[i + len(piece) :]
        else:
            text = text[:i] + piece + text[i + len(piece) :]
    return text


@PROFILES
def test_mutated_modules_parse_or_give_one_rapid_error(profile):
    @given(mutated_module())
    def check(text):
        try:
            program = parse_module(text, "m.mod")
        except RapidError as e:
            assert_one_line(e, "m.mod:")
            return
        for ins in program.instructions:  # what is accepted is finite
            for value in vars(ins).values():
                if isinstance(value, float):
                    assert math.isfinite(value)

    run_with_profile(profile, check)


NUMBERS = st.one_of(
    st.integers(0, 99).map(str),
    st.sampled_from(["1E308", "1E-308", "1E400", "9E9", "0.5", ".5", "1e+3"]),
)


@st.composite
def expression(draw, depth: int = 0) -> str:
    """A RAPID num expression of +, -, *, / over literals, some of them huge, nested."""
    if depth > 4 or draw(st.booleans()):
        return draw(NUMBERS)
    op = draw(st.sampled_from(["+", "-", "*", "/"]))
    left, right = draw(expression(depth + 1)), draw(expression(depth + 1))
    return f"({left}{op}{right})" if draw(st.booleans()) else f"{left}{op}{right}"


def python_value(text: str) -> float:
    """The same expression evaluated independently by Python floats (RAPID's num is a double
    and its operator precedence is Python's for + - * /)."""
    try:
        return float(eval(text, {"__builtins__": {}}))
    except (ZeroDivisionError, OverflowError):
        return math.nan


@PROFILES
def test_expressions_evaluate_as_doubles_or_are_refused(profile):
    @given(expression())
    def check(text):
        expected = python_value(text)
        try:
            program = parse_module(f"MODULE m\nPROC main()\nWaitTime {text};\nENDPROC\nENDMODULE\n")
        except RapidError as e:
            assert_one_line(e, "<string>:3:")
            # refused only for a reason: a non-finite value on the way, a negative or too long
            # wait, or a division by zero
            message = str(e)
            assert any(
                reason in message
                for reason in ("float range", "overflows", "must be >= 0", "longer than", "zero")
            ), message
            return
        value = program.instructions[0].time_s
        # accepted: the same double Python computes (evaluation order is the same left to
        # right), finite, and inside WaitTime's bounds
        assert value == expected
        assert 0 <= value <= MAX_INSTRUCTION_TIME_S

    run_with_profile(profile, check)


# -- station files -----------------------------------------------------------------------------

JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**30), 10**30)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=5),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=8,
)


@st.composite
def mutated_station(draw) -> dict:
    """A valid station file with one field, anywhere, replaced, deleted or added."""
    data = json.loads(station())
    paths: list[tuple] = []

    def walk(node, path):
        paths.append(path)
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, (*path, k))
        elif isinstance(node, list):
            for k, v in enumerate(node):
                walk(v, (*path, k))

    walk(data, ())
    path = draw(st.sampled_from(paths[1:]))
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    action = draw(st.sampled_from(["replace", "delete", "add"]))
    if action == "replace":
        parent[path[-1]] = draw(JSON_VALUES)
    elif action == "delete":
        del parent[path[-1]]
    elif isinstance(parent, dict):
        parent[draw(st.text(max_size=6))] = draw(JSON_VALUES)
    else:
        parent.append(draw(JSON_VALUES))
    return data


@PROFILES
def test_mutated_station_files_load_or_give_one_stations_error(profile):
    @given(mutated_station())
    def check(data):
        try:
            result = station_from_dict(loads(json.dumps(data), "s.json"), source="s.json")
        except StationsError as e:
            assert_one_line(e, "s.json")
            return
        assert result.operations and math.isfinite(result.deadline_s)

    run_with_profile(profile, check)


@PROFILES
def test_mutated_station_bytes_decode_or_give_one_error(profile):
    @given(st.binary(max_size=40), st.integers(0, 400))
    def check(junk, at):
        text = station().encode()
        raw = text[:at] + junk + text[at:]
        try:
            decoded = raw.decode("utf-8-sig")
        except UnicodeDecodeError:
            assume(False)  # read_json's byte check has its own corpus cases
        try:
            station_from_dict(loads(decoded, "s.json"), source="s.json")
        except StationsError as e:
            assert_one_line(e, "s.json")

    run_with_profile(profile, check)


# -- libraries ---------------------------------------------------------------------------------


def _library_objects(path: Path) -> list[str]:
    names: list[str] = []
    with h5py.File(path, "r") as f:
        f.visit(names.append)
    return sorted(names)


def _two_signatures() -> list:
    """Two signatures of the synthetic stand-in robot (v_tcp and acc of one operation)."""
    prog = spot_program()
    ev = SyntheticEvaluator()
    ops = operations(prog)
    ctx = ev.prepare(prog, ops)[0]
    return [
        Signature.from_sweep(sweep_operation(ops[0], ev, p, ctx, seed=7), ev.robot_name)
        for p in ("v_tcp", "acc")
    ]


@PROFILES
def test_damaged_libraries_load_or_give_one_library_error(profile, tmp_path):
    source = tmp_path / "good.h5"
    SignatureLibrary(_two_signatures(), [], {"seed": 1}).save(source)
    objects = _library_objects(source)
    # HDF5 itself refuses NUL in attribute names and strings: the damage stays writable
    no_nul = st.characters(blacklist_characters="\x00")
    attr_values = st.one_of(
        st.integers(-5, 5),
        st.floats(allow_nan=True),
        st.text(no_nul, max_size=6),
        st.just(np.zeros(2)),
    )

    @given(
        st.sampled_from(objects),
        st.sampled_from(["delete", "attribute", "drop_attribute"]),
        st.text(no_nul, min_size=1, max_size=12),
        attr_values,
    )
    def check(name, action, attr, value):
        path = tmp_path / "lib.h5"
        path.write_bytes(source.read_bytes())
        with h5py.File(path, "r+") as f:
            obj = f[name]
            if action == "delete":
                del f[name]
            elif action == "attribute":
                keys = list(obj.attrs) or [attr]
                obj.attrs[keys[len(attr) % len(keys)]] = value
            else:
                for key in list(obj.attrs)[: len(attr) % 3 + 1]:
                    del obj.attrs[key]
        try:
            SignatureLibrary.load(path)
        except LibraryError as e:
            assert_one_line(e, f"{path}: ")

    run_with_profile(profile, check)


# -- the CLI, as a subprocess, on a sample of mutants ---------------------------------------------


@given(mutated_station())
def _station_mutants(data):
    _station_mutants.found.append(data)


def test_the_cli_refuses_a_sample_of_mutants_in_one_line(tmp_path):
    """Mutated station files that the library refuses: the CLI gives exit 2, one stderr line,
    no traceback and leaves the folder as it was."""
    _station_mutants.found = []
    _station_mutants()
    refused = []
    for data in _station_mutants.found:
        try:
            station_from_dict(data, source="s.json")
        except StationsError:
            refused.append(data)
    assert len(refused) >= 3
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[2])}
    for k, data in enumerate(refused[:3]):
        folder = tmp_path / str(k)
        folder.mkdir()
        (folder / "s.json").write_text(json.dumps(data))
        before = sorted(folder.iterdir())
        proc = subprocess.run(
            [sys.executable, "-m", "stations", "optimize", "s.json", "--gantt", "g.png"],
            cwd=folder,
            capture_output=True,
            text=True,
            timeout=300,
            env=env,
        )
        assert proc.returncode == 2, proc.stderr
        assert len(proc.stderr.splitlines()) == 1 and "Traceback" not in proc.stderr
        assert proc.stderr.startswith("esig: error: s.json")
        assert sorted(folder.iterdir()) == before
