"""RAPID text a careless or hostile user writes: every case is one RapidError at the token.

Non-finite numbers, expressions too deep to evaluate, instructions that would ask for an
enormous trajectory, and the encodings and line endings of real controller files.
"""

from __future__ import annotations

import re

import pytest

from robots.errors import RapidError
from robots.rapid import parse_file, parse_module
from robots.rapid.evaluator import MAX_INSTRUCTION_TIME_S
from robots.rapid.parser import MAX_EXPRESSION_DEPTH
from robots.rapid.program import SpeedData
from robots.rapid.writer import write_file, write_program

HOME = "[[0,0,0,0,30,0],[9E9,9E9,9E9,9E9,9E9,9E9]]"


def module(body: str, data: str = "") -> str:
    return f"MODULE m\n{data}PROC main()\n{body}\nENDPROC\nENDMODULE\n"


def error_at(text: str) -> tuple[int, int, str]:
    """(line, column, message) of the RapidError that ``text`` gives."""
    with pytest.raises(RapidError) as info:
        parse_module(text, "m.mod")
    match = re.fullmatch(r"m\.mod:(\d+):(\d+): (.*)", str(info.value))
    assert match, f"not path:line:column: message: {info.value}"
    return int(match[1]), int(match[2]), match[3]


# Column of the value in "WaitTime <value>;" on line 4 of module().
WAIT_COLUMN = len("WaitTime ") + 1


@pytest.mark.parametrize("literal", ["1E400", "1e309", "179769313486231580793728" + "0" * 290])
def test_a_literal_beyond_the_float_range_is_refused_at_the_literal(literal):
    line, column, message = error_at(module(f"WaitTime {literal};"))
    assert (line, column) == (3, WAIT_COLUMN)
    assert "beyond the float range" in message


def test_the_largest_finite_literal_is_a_number():
    # 1.7976931348623157E308 is the largest double: the bound is the float range, not a cap.
    text = module(f"MoveAbsJ {HOME}, [1.7976931348623157E308,500,5000,1000], fine, tool0;")
    assert parse_module(text, "m.mod").moves[0].speed.v_tcp_m_s == pytest.approx(
        1.7976931348623157e305
    )


@pytest.mark.parametrize(
    "expression, operator_column",
    [
        ("1E308*10", 5),
        ("1E308+1E308", 5),
        ("-1E308-1E308", 6),
        ("1E300/1E-300", 5),
        ("1E400-1E400", None),  # refused already at the first literal
    ],
)
def test_an_operation_that_overflows_is_refused_at_its_operator(expression, operator_column):
    line, column, message = error_at(module(f"WaitTime {expression};"))
    assert line == 3
    if operator_column is None:
        assert column == WAIT_COLUMN and "beyond the float range" in message
    else:
        assert column == WAIT_COLUMN + operator_column and "overflows" in message


@pytest.mark.parametrize(
    "place",
    [
        "VelSet {x}, 5000;",
        "AccSet {x}, 100;",
        "MoveAbsJ [[{x},0,0,0,30,0],[9E9,9E9,9E9,9E9,9E9,9E9]], v500, fine, tool0;",
        "MoveAbsJ " + HOME + ", [{x},500,5000,1000], fine, tool0;",
        "WaitTime a{{{x}}};",
        "WaitTime 7 DIV ({x});",
    ],
)
def test_overflow_is_refused_wherever_a_num_is_read(place):
    data = "CONST num a{2} := [1, 2];\n"
    _, _, message = error_at(module(place.format(x="1E308*1E308"), data))
    assert "overflows the float range" in message


def nested_parentheses(depth: int) -> str:
    return "(" * depth + "1" + ")" * depth


def sum_of(terms: int) -> str:
    return "+".join(["1"] * terms)


@pytest.mark.parametrize(
    "build, deepest_accepted",
    [
        # the outermost expression is one level, each '(' opens one more
        (nested_parentheses, MAX_EXPRESSION_DEPTH - 1),
        # n terms make a tree n - 1 operators deep, over leaves one level deep
        (sum_of, MAX_EXPRESSION_DEPTH),
        (lambda n: "+" * n + "1", MAX_EXPRESSION_DEPTH - 1),
    ],
)
def test_expression_depth_is_bounded_exactly_at_the_limit(build, deepest_accepted):
    ok = parse_module(module(f"WaitTime {build(deepest_accepted)};"), "m.mod")
    assert len(ok.instructions) == 1
    line, _, message = error_at(module(f"WaitTime {build(deepest_accepted + 1)};"))
    assert line == 3 and "deeper than" in message


@pytest.mark.parametrize("text", [nested_parentheses(100_000), sum_of(50_000), "-" * 100_000 + "1"])
def test_huge_expressions_are_a_rapid_error_not_a_recursion_error(text):
    _, _, message = error_at(module(f"WaitTime {text};"))
    assert "deeper than" in message


def test_wait_and_move_times_are_bounded_at_the_instruction():
    limit = MAX_INSTRUCTION_TIME_S
    assert parse_module(module(f"WaitTime {limit:g};"), "m.mod").instructions[0].time_s == limit
    line, column, message = error_at(module(f"WaitTime {limit:g}+0.001;"))
    assert (line, column) == (3, WAIT_COLUMN) and "longer than" in message
    move = f"MoveAbsJ {HOME}, v500\\T:=1E9, fine, tool0;"
    line, _, message = error_at(module(move))
    assert line == 3 and "\\T 1e+09 s is longer than" in message


BODY = "MoveAbsJ " + HOME + ", v500, fine, tool0;\n  WaitTime 1;\n  WaitTime nowhere;"


@pytest.mark.parametrize("newline", ["\n", "\r\n", "\r"])
def test_line_numbers_are_right_on_any_line_ending(newline):
    text = module(BODY).replace("\n", newline)
    # MODULE, PROC, MoveAbsJ, WaitTime 1, then line 5: WaitTime nowhere
    assert error_at(text)[:2] == (5, len("  WaitTime ") + 1)


def test_comments_end_at_a_lone_cr():
    text = module("! a comment\r  WaitTime 2;").replace("\n", "\r")
    assert parse_module(text, "m.mod").instructions[0].time_s == 2.0


def test_a_cr_file_is_rewritten_with_cr_line_endings_only():
    program = parse_module(module(f"  MoveAbsJ {HOME}, v500, fine, tool0;").replace("\n", "\r"))
    out = write_program(program, {0: SpeedData(0.25, 8.7, 5.0, 17.4)})
    assert "\n" not in out
    assert parse_module(out, "m.mod").moves[0].speed.v_tcp_m_s == pytest.approx(0.25, rel=1e-12)


def test_a_utf8_byte_order_mark_is_read_and_kept(tmp_path):
    plain = module(f"  MoveAbsJ {HOME}, v500, fine, tool0;")
    source = tmp_path / "bom.mod"
    source.write_bytes(b"\xef\xbb\xbf" + plain.encode())
    with_bom = parse_file(source)
    without = parse_module(plain, str(source))

    def meaning(m):
        return (m.kind, m.target, m.speed, m.zone, m.tool, m.source)

    assert [meaning(m) for m in with_bom.moves] == [meaning(m) for m in without.moves]
    # positions count from the first character after the mark
    assert with_bom.moves[0].source.line == 3
    out = write_file(with_bom, {0: SpeedData(0.25, 8.7, 5.0, 17.4)}, tmp_path / "out.mod")
    assert out.read_bytes().startswith(b"\xef\xbb\xbf")


@pytest.mark.parametrize(
    "encoding, named",
    [("utf-16", "UTF-16"), ("utf-16-be", "UTF-16"), ("utf-32", "UTF-32"), ("utf-16-le", "UTF-16")],
)
def test_wide_encodings_are_refused_by_name(tmp_path, encoding, named):
    path = tmp_path / "wide.mod"
    path.write_bytes(module("WaitTime 1;").encode(encoding))
    with pytest.raises(RapidError, match=rf"^{re.escape(str(path))}: the file is {named}"):
        parse_file(path)


def test_latin1_stays_accepted(tmp_path):
    path = tmp_path / "latin1.mod"
    path.write_bytes(module("! Schweißpunkt\n  WaitTime 1;").encode("latin-1"))
    assert parse_file(path).instructions[0].time_s == 1.0
