"""One RAPID module, text or file, to a :class:`~robots.rapid.program.Program` in SI units."""

from __future__ import annotations

import bisect
import math
from pathlib import Path

from robots.errors import RapidError
from robots.rapid.executor import Executor
from robots.rapid.parser import Parser
from robots.rapid.program import (
    Program,
)
from robots.rapid.tokens import line_end, tokenize


def parse_module(
    text: str,
    path: str = "<string>",
    entry: str = "main",
    vmax_m_s: float | None = None,
) -> Program:
    """Parse one RAPID module and flatten its entry PROC to SI instructions.

    Args:
        text: the module's source.
        path: the file name used in messages and in every :class:`SourceRef`.
        entry: name of the entry PROC (case-insensitive).
        vmax_m_s: the robot type's maximum TCP speed [m/s], the v_tcp of the predefined
            ``vmax``. None leaves vmax's v_tcp at ``math.inf``: the planner's caps (the robot's
            limits, VelSet Max) then decide, as the controller's "as fast as possible".

    Returns:
        The program: instructions in execution order (own PROCs inlined), module data in SI,
        and the source text with the positions the writer needs.

    Raises:
        RapidError: ``path:line:column: <what> <token>`` for a syntax error, unknown or
            duplicate data, a bad aggregate, a wrong argument count, a missing entry PROC,
            or anything outside the subset of ``robots/rapid/RAPID_SUBSET.md``.
    """
    if vmax_m_s is not None and not (math.isfinite(vmax_m_s) and vmax_m_s > 0):
        raise RapidError(f"{path}: vmax_m_s must be a finite speed > 0 m/s, got {vmax_m_s!r}")
    tokens = tokenize(text, path)
    module = Parser(tokens, path).module()
    executor = Executor(module, path, text, vmax_m_s)
    executor.declare_module()
    instructions = executor.run(entry)
    anchor = module.last_leading_decl.end if module.last_leading_decl else module.header_end
    following = tokens[bisect.bisect_left(tokens, anchor.end, key=lambda t: t.start)]
    same_line = following.kind != "eof" and following.line == anchor.line
    declarations_end = anchor.end if same_line else line_end(text, anchor.end)
    entry_name = executor.routines[entry.lower()].name.text
    return Program(
        path=path,
        module_name=module.name.text,
        entry=entry_name,
        instructions=tuple(instructions),
        data=executor.data,
        text=text,
        declarations_end=declarations_end,
    )


def parse_file(path: str | Path, entry: str = "main", vmax_m_s: float | None = None) -> Program:
    """Read and parse a RAPID module file (UTF-8 with or without a byte-order mark, else
    Latin-1; line endings LF, CR LF or CR, kept as they are).

    See :func:`parse_module` for the arguments and errors; a UTF-16 or UTF-32 file (a
    byte-order mark, or NUL bytes) is refused by name, not read as Latin-1 noise.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise RapidError(f"{path}: cannot read RAPID module: {e.strerror}") from e
    encoding = _unicode_encoding(raw)
    if encoding is not None:
        raise RapidError(
            f"{path}: the file is {encoding}; esig reads RAPID modules in UTF-8 or Latin-1 "
            "(re-save it as UTF-8)"
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")  # controllers write ISO 8859-1 files
    return parse_module(text, str(path), entry=entry, vmax_m_s=vmax_m_s)


_BYTE_ORDER_MARKS = (
    (b"\xff\xfe\x00\x00", "UTF-32 (little-endian byte-order mark)"),
    (b"\x00\x00\xfe\xff", "UTF-32 (big-endian byte-order mark)"),
    (b"\xff\xfe", "UTF-16 (little-endian byte-order mark)"),
    (b"\xfe\xff", "UTF-16 (big-endian byte-order mark)"),
)


def _unicode_encoding(raw: bytes) -> str | None:
    """The name of a wide Unicode encoding ``raw`` is in, or None for a byte encoding."""
    for mark, name in _BYTE_ORDER_MARKS:
        if raw.startswith(mark):
            return name
    if b"\x00" in raw:  # never in UTF-8 or Latin-1 text; every other byte of UTF-16 ASCII
        return "UTF-16 or UTF-32 without a byte-order mark (it contains NUL bytes)"
    return None
