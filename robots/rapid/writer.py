"""Write a parsed RAPID program back with new speeds: an edit of the source, not a rewrite.

The speed argument of each chosen move (at the offsets the parser kept in
:attr:`~robots.rapid.program.MoveInstruction.speed_span`) is replaced by the name of a new
``CONST speeddata`` declaration, inserted beside the module's other declarations
(:attr:`~robots.rapid.program.Program.declarations_end`). Every other byte of the module (comments,
layout, line endings, the other moves) is kept as it was.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from robots.errors import RapidError
from robots.provenance import atomic_output, provenance
from robots.rapid.module import parse_module
from robots.rapid.program import MoveInstruction, Program, SpeedData
from robots.rapid.tokens import line_end, tokenize

__all__ = ["format_rapid_number", "write_file", "write_program"]

# RAPID identifiers have at most 32 characters (ABB technical reference, "Identifiers").
_MAX_NAME_LENGTH = 32
# Printed values re-parse to the same SI value within this relative error: far inside the
# 1e-9 a retimed duration may drift, and the shortest such decimal keeps the file readable.
_ROUND_TRIP_RELATIVE = 1e-12


def format_rapid_number(value: float) -> str:
    """The shortest positional decimal that reads back as ``value`` within 1e-12 relative.

    Raises:
        RapidError: a value that is not finite.
    """
    if not math.isfinite(value):
        raise RapidError(f"cannot write non-finite number {value!r} to RAPID")
    if value == 0.0:
        return "0"
    for digits in range(1, 18):
        candidate = float(f"{value:.{digits}g}")
        if abs(candidate - value) <= _ROUND_TRIP_RELATIVE * abs(value):
            break
    return np.format_float_positional(candidate, unique=True, trim="-")


def _speed_aggregate(speed: SpeedData) -> str:
    """``[v_tcp, v_ori, v_leax, v_reax]`` in RAPID units (mm/s, deg/s, mm/s, deg/s)."""
    values = (
        speed.v_tcp_m_s * 1000.0,
        math.degrees(speed.v_ori_rad_s),
        speed.v_leax_m_s * 1000.0,
        math.degrees(speed.v_reax_rad_s),
    )
    return "[" + ", ".join(format_rapid_number(v) for v in values) + "]"


def _check_speed(index: int, speed: SpeedData) -> None:
    labels = ("v_tcp_m_s", "v_ori_rad_s", "v_leax_m_s", "v_reax_rad_s")
    for label in labels:
        value = getattr(speed, label)
        if not (math.isfinite(value) and value > 0):
            raise RapidError(
                f"new speed for instruction {index}: {label} must be finite and > 0, got {value!r}"
            )


def _indentation(text: str, module_line_end: int) -> str:
    """The indentation of the module's first non-blank line after the MODULE line."""
    for line in text[module_line_end:].splitlines():
        if line.strip():
            return line[: len(line) - len(line.lstrip())]
    return "  "


def _changes_by_span(
    program: Program, new_speeds: Mapping[int, SpeedData]
) -> dict[tuple[int, int], tuple[int, SpeedData]]:
    """The requested changes by the source span of the speed argument they edit: (start,
    end) → (first instruction index, speed); checks each index and speed (see
    :func:`write_program` for what is refused)."""
    by_span: dict[tuple[int, int], tuple[int, SpeedData]] = {}
    for index in sorted(new_speeds):
        speed = new_speeds[index]
        if not 0 <= index < len(program.instructions):
            raise RapidError(
                f"{program.path}: instruction index {index} out of range "
                f"0..{len(program.instructions) - 1}"
            )
        move = program.instructions[index]
        if not isinstance(move, MoveInstruction):
            raise RapidError(
                f"{move.source}: instruction {index} is {type(move).__name__}, not a move; "
                f"moves are at {list(program.move_indices)}"
            )
        if move.speed_span is None:
            raise RapidError(f"{move.source}: move {index} has no source span of its speed")
        if move.time_s is not None:
            raise RapidError(
                f"{move.speed_span.source}: move {index} ({move.kind}) has \\T:={move.time_s:g}; "
                "its duration is set by time, not speed data, so the writer leaves it alone"
            )
        _check_speed(index, speed)
        key = (move.speed_span.start, move.speed_span.end)
        if key in by_span:
            first, other = by_span[key]
            if _speed_aggregate(other) != _speed_aggregate(speed):
                raise RapidError(
                    f"{move.speed_span.source}: moves {first} and {index} come from the same "
                    f"source (an inlined PROC) but got different speeds {_speed_aggregate(other)}"
                    f" and {_speed_aggregate(speed)}"
                )
            continue
        by_span[key] = (index, speed)
    return by_span


def write_program(
    program: Program,
    new_speeds: Mapping[int, SpeedData],
    name_prefix: str = "vOpt",
    comment: str | None = None,
) -> str:
    """The program's module text with new speed data for some moves.

    For each ``i`` in ``new_speeds``, the speed argument of ``program.instructions[i]`` is
    replaced by ``<name_prefix>_<i>`` (``_<i>_2``, ... if that name is taken), declared as
    ``CONST speeddata vOpt_12 := [812.4, 500, 5000, 1000];`` after the last module-level
    declaration (or the MODULE line). A ``\\V`` on the replaced argument is dropped, since
    it would override the new v_tcp. A move with ``\\T`` is refused: its duration is set by
    time, not by speed data. A move inlined from a PROC that runs more than once shares its
    source with the other runs: they may only receive equal speeds.

    Args:
        program: a program from :func:`robots.rapid.parse_module` (with its source text).
        new_speeds: instruction index → new speed data (SI; the ``name`` field is ignored).
        name_prefix: start of the new data names, a RAPID identifier.
        comment: one line written as a ``!`` comment above the new declarations, or None.

    Returns:
        The module text. With no new speeds it is ``program.text`` unchanged.

    Raises:
        RapidError: an index that is not a move, a ``\\T`` move, a speed that is not finite
            and positive, conflicting speeds for one source location, a bad prefix, or a
            program without source text.
    """
    text = program.text
    if not new_speeds:
        return text
    if not text or program.declarations_end is None:
        raise RapidError(
            f"{program.path}: program has no RAPID source to edit (parse it from text)"
        )
    if not (name_prefix[:1].isalpha() and all(c.isalnum() or c == "_" for c in name_prefix)):
        raise RapidError(
            f"name_prefix {name_prefix!r} is not a RAPID identifier (a letter, then letters, "
            "digits or '_')"
        )
    if comment is not None and ("\n" in comment or "\r" in comment):
        raise RapidError(f"comment must be one line, got {comment!r}")

    by_span = _changes_by_span(program, new_speeds)

    tokens = tokenize(text, program.path)
    taken = {t.text.lower() for t in tokens if t.kind == "ident"}
    newline = "\r\n" if "\r\n" in text else "\r" if "\r" in text and "\n" not in text else "\n"
    offset = program.declarations_end
    module_line_end = line_end(text, tokens[0].start)
    indent = _indentation(text, module_line_end) if module_line_end < len(text) else "  "
    declarations: list[str] = []
    if comment is not None:
        declarations.append(f"{indent}! {comment}".rstrip())
    edits: list[tuple[int, int, str]] = []
    for (start, end), (index, speed) in sorted(by_span.items()):
        name = f"{name_prefix}_{index}"
        suffix = 2
        while name.lower() in taken:
            name = f"{name_prefix}_{index}_{suffix}"
            suffix += 1
        if len(name) > _MAX_NAME_LENGTH:
            raise RapidError(f"data name '{name}' longer than {_MAX_NAME_LENGTH} characters")
        taken.add(name.lower())
        declarations.append(f"{indent}CONST speeddata {name} := {_speed_aggregate(speed)};")
        if start < offset:  # cannot happen for a parsed program: routines follow the anchor
            raise RapidError(
                f"{program.path}: speed argument at offset {start} precedes the declarations"
            )
        edits.append((start, end, name))
    block = newline.join(declarations) + newline
    if text[offset - 1 : offset] not in ("\n", "\r"):
        block = newline + block  # the anchor line has no newline of its own (or goes on)
    edits.append((offset, offset, block))

    pieces: list[str] = []
    cursor = 0
    for start, end, replacement in sorted(edits, key=lambda e: (e[0], e[1])):
        pieces += [text[cursor:start], replacement]
        cursor = end
    pieces.append(text[cursor:])
    out = "".join(pieces)

    _verify(program, new_speeds, out)
    return out


def _verify(program: Program, new_speeds: Mapping[int, SpeedData], out: str) -> None:
    """Re-parse the written text: the chosen moves must carry the new speeds."""
    reparsed = parse_module(out, program.path, entry=program.entry)
    if len(reparsed.instructions) != len(program.instructions):
        raise RapidError(
            f"{program.path}: written module has {len(reparsed.instructions)} instructions, "
            f"expected {len(program.instructions)} (writer defect)"
        )
    for index, speed in new_speeds.items():
        got = reparsed.instructions[index].speed  # type: ignore[union-attr]
        for label in ("v_tcp_m_s", "v_ori_rad_s", "v_leax_m_s", "v_reax_rad_s"):
            want, have = getattr(speed, label), getattr(got, label)
            if not abs(have - want) <= 1e-9 * abs(want):
                raise RapidError(
                    f"{program.path}: move {index} re-parses with {label}={have!r}, "
                    f"expected {want!r} (writer defect)"
                )


def write_file(
    program: Program,
    new_speeds: Mapping[int, SpeedData],
    path: str | os.PathLike,
    name_prefix: str = "vOpt",
) -> Path:
    """Write :func:`write_program`'s text to ``path`` atomically (never a partial file).

    When speeds change, a ``!`` comment above the new declarations records the provenance
    (esig version, time, source file). Line endings are kept as in the source.

    Returns:
        The path written.
    """
    comment = None
    if new_speeds:
        record = provenance(source=program.path, moves=",".join(map(str, sorted(new_speeds))))
        comment = "esig: " + "; ".join(f"{k}={v}" for k, v in record.items())
    text = write_program(program, new_speeds, name_prefix=name_prefix, comment=comment)
    path = Path(path)
    with atomic_output(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(text)
    return path
