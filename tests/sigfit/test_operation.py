"""Cutting a program into move operations, and changing one motion parameter of one."""

from __future__ import annotations

import math

import pytest

from robots.rapid.program import AccSet, MoveInstruction, WaitTime
from sigfit import SweepError, operations
from tests.sigfit.programs import spot_program


def test_stop_points_cut_the_program():
    prog = spot_program(n_welds=3)
    ops = operations(prog)
    # MoveJ z10, AllocateZone, MoveL z10, SpotL | SpotL | SpotL | WaitTime, AccSet | MoveL z10,
    # MoveJ fine: four operations; WaitTime and the welds are process steps.
    assert [o.instruction_indices for o in ops] == [(0, 1, 2, 3), (4,), (5,), (8, 9)]
    assert [o.operation_id for o in ops] == [f"Tspot.op{k:02d}" for k in range(4)]
    for o in ops:
        assert not any(isinstance(i, WaitTime) for i in o.instructions)
        last = o.instructions[-1]
        assert isinstance(last, MoveInstruction) and (last.zone.finep or last.kind == "SpotL")


def test_start_stop_points_and_settings():
    prog = spot_program(n_welds=2)
    ops = operations(prog)
    # The cycle closes: the first operation starts where the last one ends.
    assert ops[0].cyclic_start and ops[0].start_index == ops[-1].instruction_indices[-1]
    for prev, op in zip(ops, ops[1:], strict=False):
        assert not op.cyclic_start and op.start_index == prev.instruction_indices[-1]
    # The AccSet 70 before the last run is in force at its start, not part of its slice.
    assert ops[-1].settings.acc_percent == 70.0
    assert not any(isinstance(i, AccSet) for i in ops[-1].instructions)
    assert ops[0].settings.acc_percent == 100.0


def test_with_parameter_caps_speeds_and_sets_accset():
    op = operations(spot_program())[0]
    ref = op.reference_value("v_tcp")
    assert ref == max(m.speed.v_tcp_m_s for m in op.moves)
    # MoveJ v7000, MoveL v2000, SpotL v1500: a 1.8 m/s setting caps the first two (as VelSet
    # Max would) and leaves the SpotL, programmed slower, as written; 1.0 m/s caps all three.
    for cap, expected in ((1.8, (1.8, 1.8, 1.5)), (1.0, (1.0, 1.0, 1.0))):
        instructions, settings = op.with_parameter("v_tcp", cap)
        moves = [i for i in instructions if isinstance(i, MoveInstruction)]
        assert tuple(m.speed.v_tcp_m_s for m in moves) == expected
        for new, old in zip(moves, op.moves, strict=True):
            assert new.speed.v_ori_rad_s == old.speed.v_ori_rad_s
            assert new.target == old.target
            assert new.speed is old.speed or new.speed.name is None  # changed speeds are unnamed
    _, settings = op.with_parameter("acc", 40.0)
    assert settings.acc_percent == 40.0 and settings.ramp_percent == 100.0
    # RAPID clamps AccSet at 20 % and 10 % (RAPID.md); a sweep never goes below.
    assert op.lowest_value("acc") == 20.0 and op.lowest_value("ramp") == 10.0
    assert op.lowest_value("v_tcp") == pytest.approx(0.005)
    assert op.lowest_value("v_ori") == pytest.approx(0.01 * math.radians(500.0))


def test_bad_parameter():
    op = operations(spot_program())[0]
    with pytest.raises(SweepError, match="allowed: v_tcp, v_ori, acc, ramp"):
        op.with_parameter("speed", 1.0)
    with pytest.raises(SweepError, match="must be > 0"):
        op.with_parameter("v_tcp", 0.0)
