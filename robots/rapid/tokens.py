"""RAPID text to tokens: every token carries its line, column and character offsets."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from robots.errors import RapidError


@dataclass(frozen=True)
class Token:
    """One lexical token.

    Attributes:
        kind: ``"ident"``, ``"num"``, ``"string"``, ``"op"`` or ``"eof"``.
        text: the token as written (for a string: with its quotes).
        line: 1-based line.
        column: 1-based column (characters; a tab counts as one).
        start: offset of its first character in the text.
        end: offset one past its last character.
    """

    kind: str
    text: str
    line: int
    column: int
    start: int
    end: int

    @cached_property
    def upper(self) -> str:
        return self.text.upper()

    def error(self, path: str, message: str) -> RapidError:
        """The error ``path:line:column: message`` at this token."""
        return rapid_error(path, self.line, self.column, message)

    def shown(self) -> str:
        """The token for a message: quoted, or ``end of file``."""
        return "end of file" if self.kind == "eof" else f"'{self.text}'"


def rapid_error(path: str, line: int, column: int, message: str) -> RapidError:
    """Every RAPID error: ``path:line:column: message``."""
    return RapidError(f"{path}:{line}:{column}: {message}")


_TWO_CHAR_OPS = (":=", "<>", "<=", ">=")
_ONE_CHAR_OPS = "[]{}(),;\\+-*/:<>=.?%"


#: A UTF-8 byte-order mark, decoded: skipped like whitespace at the start of the text, so the
#: writer keeps it where it was.
BYTE_ORDER_MARK = "\ufeff"


def newline_length(text: str, i: int) -> int:
    """Length of the line ending at ``text[i]``: 2 for CR LF, 1 for LF or a lone CR (old Mac
    files), 0 when ``text[i]`` ends no line."""
    c = text[i]
    if c == "\n":
        return 1
    if c == "\r":
        return 2 if text[i + 1 : i + 2] == "\n" else 1
    return 0


def line_end(text: str, offset: int) -> int:
    """Offset just past the line ending (LF, CR LF or CR) of the line containing ``offset``."""
    lf = text.find("\n", offset)
    cr = text.find("\r", offset)
    if cr >= 0 and (lf < 0 or cr < lf):
        return cr + newline_length(text, cr)
    return len(text) if lf < 0 else lf + 1


def tokenize(text: str, path: str = "<string>") -> list[Token]:
    """Split RAPID text into tokens; ``!`` comments and whitespace are dropped.

    A leading ``%%% ... %%%`` header block (old .prg/.mod files) is skipped like a comment, and
    so is a leading byte-order mark. Lines end at LF, CR LF or a lone CR: line numbers are right
    on any of them.

    Raises:
        RapidError: an unterminated string, a character RAPID does not use, or a number
            literal beyond the float range (``1E400``; RAPID's num is a float).
    """
    tokens: list[Token] = []
    n = len(text)
    i = 0
    line = 1
    line_start = 0

    def err(pos: int, message: str) -> RapidError:  # before there is a token to point at
        return rapid_error(path, line, pos - line_start + 1, message)

    if text.startswith(BYTE_ORDER_MARK):
        i = line_start = 1
    if text[i:].lstrip().startswith("%%%"):
        first = text.index("%%%", i)
        close = text.find("%%%", first + 3)
        if close < 0:
            raise rapid_error(path, 1, 1, "unterminated '%%%' header block")
        while i < close + 3:
            step = newline_length(text, i)
            i += step or 1
            if step:
                line += 1
                line_start = i

    while i < n:
        c = text[i]
        step = newline_length(text, i)
        if step:
            i += step
            line += 1
            line_start = i
            continue
        if c in " \t\f\v":
            i += 1
            continue
        if c == "!":
            while i < n and text[i] not in "\n\r":
                i += 1
            continue
        col = i - line_start + 1
        if c.isalpha() or c == "_":
            j = i + 1
            while j < n and (text[j].isalnum() or text[j] == "_"):
                j += 1
            tokens.append(Token("ident", text[i:j], line, col, i, j))
            i = j
            continue
        if c.isdigit() or (c == "." and i + 1 < n and text[i + 1].isdigit()):
            j = i
            while j < n and text[j].isdigit():
                j += 1
            if j < n and text[j] == ".":
                j += 1
                while j < n and text[j].isdigit():
                    j += 1
            if j < n and text[j] in "eE":
                k = j + 1
                if k < n and text[k] in "+-":
                    k += 1
                if k < n and text[k].isdigit():
                    while k < n and text[k].isdigit():
                        k += 1
                    j = k
                else:
                    raise err(i, f"malformed number '{text[i:k]}'")
            if j < n and (text[j].isalpha() or text[j] == "_"):
                raise err(i, f"malformed number '{text[i : j + 1]}'")
            if not math.isfinite(float(text[i:j])):
                raise err(i, f"number '{text[i:j]}' is beyond the float range (about 1.8E308)")
            tokens.append(Token("num", text[i:j], line, col, i, j))
            i = j
            continue
        if c == '"':
            j = i + 1
            while True:
                if j >= n or text[j] in "\n\r":
                    raise err(i, "unterminated string")
                if text[j] == '"':
                    if j + 1 < n and text[j + 1] == '"':
                        j += 2
                        continue
                    break
                j += 2 if text[j] == "\\" and j + 1 < n and text[j + 1] == "\\" else 1
            tokens.append(Token("string", text[i : j + 1], line, col, i, j + 1))
            i = j + 1
            continue
        if text[i : i + 2] in _TWO_CHAR_OPS:
            tokens.append(Token("op", text[i : i + 2], line, col, i, i + 2))
            i += 2
            continue
        if c in _ONE_CHAR_OPS:
            tokens.append(Token("op", c, line, col, i, i + 1))
            i += 1
            continue
        raise err(i, f"unexpected character {c!r}")
    tokens.append(Token("eof", "", line, i - line_start + 1, n, n))
    return tokens


def string_value(token: Token) -> str:
    return token.text[1:-1].replace('""', '"').replace("\\\\", "\\")
