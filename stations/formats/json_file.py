"""Reading a JSON file the way every esig reader does: one error naming the file and the
problem, never a ``UnicodeDecodeError``, ``RecursionError`` or a silent ``NaN``.

JSON is RFC 8259: UTF-8 (a leading byte-order mark is tolerated, as many editors write one),
no ``NaN``/``Infinity``, and numbers that fit a double. Nesting is bounded by
:data:`MAX_JSON_DEPTH`, far above what any esig file needs (a station file is 4 deep).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from stations.errors import StationFileError

#: The deepest nesting of arrays and objects accepted. Estimated: eight times the deepest esig
#: file (station file: top level → operations → operation → signature.psi), and far inside
#: Python's recursion limit, which the decoder would otherwise hit with a ``RecursionError``.
MAX_JSON_DEPTH = 32


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number (RFC 8259)")


def read_json(path: str | os.PathLike, error: type[Exception] = StationFileError) -> Any:
    """The decoded JSON of ``path``.

    Raises:
        ``error`` (StationFileError by default): the file is missing or unreadable, is not
            UTF-8 (the byte offset of the first bad byte), is not JSON (line and column),
            holds NaN/Infinity or a number beyond the float range, or nests deeper than
            :data:`MAX_JSON_DEPTH`.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError as e:
        raise error(f"{path}: cannot read (file not found)") from e
    except OSError as e:
        raise error(f"{path}: cannot read ({e.strerror or e})") from e
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        what = (
            "is UTF-16 (byte-order mark)"
            if raw[:2] in (b"\xff\xfe", b"\xfe\xff")
            else f"byte {e.start} (0x{raw[e.start]:02x}) is not UTF-8"
        )
        raise error(f"{path}: {what}; JSON files are UTF-8 (RFC 8259)") from None
    return loads(text, str(path), error)


def loads(text: str, source: str, error: type[Exception] = StationFileError) -> Any:
    """:func:`read_json` on text already read; ``source`` names it in messages."""
    depth, in_string, escaped = 0, False, False
    for line_no, line in enumerate(text.splitlines(), start=1):
        for col, c in enumerate(line, start=1):  # nesting counted before decoding
            if in_string:
                if escaped:
                    escaped = False
                elif c == "\\":
                    escaped = True
                elif c == '"':
                    in_string = False
                continue
            if c == '"':
                in_string = True
            elif c in "[{":
                depth += 1
                if depth > MAX_JSON_DEPTH:
                    raise error(
                        f"{source}:{line_no}:{col}: JSON nested deeper than {MAX_JSON_DEPTH} levels"
                    )
            elif c in "]}":
                depth -= 1
    try:
        data = json.loads(text, parse_constant=_refuse_constant)
    except json.JSONDecodeError as e:
        raise error(f"{source}:{e.lineno}:{e.colno}: invalid JSON: {e.msg}") from None
    except ValueError as e:
        raise error(f"{source}: invalid JSON: {e}") from None
    _check_finite(data, source, error)
    return data


def _check_finite(data: Any, source: str, error: type[Exception]) -> None:
    """Refuse a number that decoded to ±inf (``1e400``): JSON numbers must fit a double here."""
    stack: list[tuple[str, Any]] = [("", data)]
    while stack:
        where, value = stack.pop()
        if isinstance(value, float) and not math.isfinite(value):
            raise error(f"{source}: {where or 'top level'}: number beyond the float range")
        if isinstance(value, dict):
            stack += [(f"{where}.{k}" if where else str(k), v) for k, v in value.items()]
        elif isinstance(value, list):
            stack += [(f"{where}[{i}]", v) for i, v in enumerate(value)]
