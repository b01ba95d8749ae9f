"""Robot code out: optimised durations d_i → motion settings → RAPID modules (thesis §3.1).

For every move operation the optimiser stretched, the operation's signature is inverted
(:meth:`sigfit.signature.Signature.setting_for_duration`) to a parameter and its value: the
swept parameter, or, on an envelope signature (several parameters swept, thesis L225), the
parameter that achieved the envelope point nearest d_i. That value is written into the robot
code:

- ``v_tcp`` / ``v_ori``: **one cap for all the operation's moves** — every move programmed
  faster than the value gets the value, a slower one keeps its speeddata, exactly as the sweep
  did (:meth:`sigfit.operation.Operation.with_parameter`, which says why a cap); the signature
  describes that family of motions and no other, so other per-move speeds would leave the
  curve the optimiser used. The writer gives each changed move its own ``CONST speeddata``
  and leaves the others as written.
- ``acc`` / ``ramp``: ``AccSet`` with the new value on a line before the operation's first
  move and ``AccSet`` back to the values in force after its last move.

The inversion interpolates the sweep's planned durations; the planner is not linear in the
parameter between sweep points, so each value is refined by re-planning the operation
(:func:`refine_setting`: bracket, then false position guarded by bisection on log(value))
until the planned duration is within ``refine_tolerance`` below d_i. An operation that no
setting brings within :data:`DURATION_TOLERANCE` (2 %) of d_i is a :class:`RetimeError`
naming it, never a silently kept programmed speed. The written modules are then parsed and
planned again by the caller (the demo): that is the check that the robot code reproduces the
optimised durations, not the refinement itself.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from robots.rapid import parse_module
from robots.rapid.program import AccSet, MoveInstruction, Program
from robots.rapid.writer import format_rapid_number, write_program
from sigfit.operation import PARAMETERS, Operation, operations
from stations.errors import StationsError

#: The refinement stops once the planned duration is within this below d_i (well inside the
#: 2 % the written program must meet; one planner sample is 1 ms, 0.3 % of a 0.3 s move).
REFINE_TOLERANCE = 0.005
#: What the written program must meet: planned within this of d_i, or the operation is an
#: error (2 %: the issue's bound; a setting that misses it would make the optimiser's
#: energy and the program's behaviour disagree).
DURATION_TOLERANCE = 0.02
#: Plans per operation at most: a secant start, up to 6 to bracket, then bisection steps
#: that halve log(value) (24 reach a 1e-6 bracket from a factor-2 one with room to spare).
MAX_REFINE_PLANS = 24
# A bracket narrower than this in log(value) holds a step of the planned duration: no
# setting lies between its ends (relative 1e-7: far below any speed data RAPID can write).
_STEP_LOG_WIDTH = 1e-7


class RetimeError(StationsError):
    """An operation whose optimised duration no setting of its parameter reaches within
    :data:`DURATION_TOLERANCE` (shorter than its fastest, longer than its slowest, or inside
    a step of the planned duration)."""


@dataclass(frozen=True)
class Refinement:
    """The outcome of :func:`refine_setting`.

    Attributes:
        value: the best setting: the largest planned duration not above the target (or the
            programmed setting when even it is slower than the target) [m/s, rad/s, %].
        planned_duration_s: its planned duration [s].
        n_plans: plans used.
        bracket: ((faster value, its duration), (slower value, its duration)) around the
            target at the end, or None when the target was not bracketed.
    """

    value: float
    planned_duration_s: float
    n_plans: int
    bracket: tuple[tuple[float, float], tuple[float, float]] | None = None


def refine_setting(
    plan: Callable[[float], float],
    value0: float,
    target_s: float,
    lo: float,
    hi: float,
    tolerance: float = REFINE_TOLERANCE,
) -> Refinement:
    """The setting in [lo, hi] whose planned duration comes closest to ``target_s`` from below.

    Never above the target (when a setting reaches it), so that the written station cannot
    miss the deadline the optimiser met. The planned duration falls as the setting rises,
    up to the small steps a time law still has (robots/motion/MOTION.md); the search keeps a
    bracket (a faster setting with d <= target, a slower one with d > target), so a step
    cannot lose it: bracket from the signature's inversion ``value0`` (geometric steps, the
    duration taken as ∝ 1/value), then false position on log(value) guarded by bisection,
    until the best duration is within ``tolerance`` below the target or the bracket has
    shrunk onto a step. The caller decides whether the result is good enough.

    Args:
        plan: ``plan(value) -> planned duration [s]`` of the operation.
        value0: the first guess; lo, hi: the allowed settings (hi = the programmed one).
        target_s: d_i [s].
        tolerance: stop once target·(1 − tolerance) <= d <= target.
    """
    n = 0
    best: tuple[float, float] | None = None  # (value, d), d <= target, the largest d

    def planned(v: float) -> float:
        nonlocal n, best
        n += 1
        # exp(log lo) can fall an ulp below lo (exp(log 20) = 19.999999999999996, below
        # AccSet's 20 % floor, which MotionSettings refuses): stay within [lo, hi].
        v = min(max(v, lo), hi)
        d = float(plan(v))
        if d <= target_s and (best is None or d > best[1]):
            best = (v, d)
        return d

    def done() -> bool:
        return best is not None and best[1] >= target_s * (1.0 - tolerance)

    d_hi = planned(hi)
    if d_hi > target_s:  # not even the programmed setting is that fast
        return Refinement(hi, d_hi, n)
    # fast = (log value, d) with d <= target; slow = one with d > target.
    fast, slow = (math.log(hi), d_hi), None
    value = min(max(value0, lo), hi)
    if value < hi and not done():
        d = planned(value)
        if d > target_s:
            slow = (math.log(value), d)
        else:
            fast = (math.log(value), d)
    n_bracket = 0
    while slow is None and not done() and n < MAX_REFINE_PLANS:
        if fast[0] <= math.log(lo) + 1e-12:
            return Refinement(*best, n)  # even the slowest setting is faster than d_i
        # d ∝ 1/value would put d_i at value·d/target; go 20 % further, doubling the
        # overshoot each time the guess is still too fast.
        overshoot = 0.2 * 2.0**n_bracket
        n_bracket += 1
        x = max(math.log(lo), fast[0] - math.log(target_s / fast[1]) - overshoot)
        d = planned(math.exp(x))
        if d > target_s:
            slow = (x, d)
        else:
            fast = (x, d)
    while slow is not None and not done() and n < MAX_REFINE_PLANS:
        width = fast[0] - slow[0]
        if width < _STEP_LOG_WIDTH:
            break  # a step of the planned duration: nothing in between
        # False position on (log value, d − target), kept off the ends by a bisection guard.
        f_fast, f_slow = fast[1] - target_s, slow[1] - target_s
        x = fast[0] - f_fast * width / (f_fast - f_slow)
        if not slow[0] + 0.1 * width <= x <= fast[0] - 0.1 * width:
            x = 0.5 * (slow[0] + fast[0])
        d = planned(math.exp(x))
        if d > target_s:
            slow = (x, d)
        else:
            fast = (x, d)
    bracket = None
    if slow is not None:
        bracket = ((math.exp(fast[0]), fast[1]), (math.exp(slow[0]), slow[1]))
    return Refinement(best[0], best[1], n, bracket)


@dataclass(frozen=True)
class RetimedOperation:
    """One move operation's new setting.

    Attributes:
        operation_id: the operation.
        parameter: the signature's parameter (``v_tcp``, ``v_ori``, ``acc``, ``ramp``).
        reference_value: the programmed value (the sweep's fastest setting) [m/s, rad/s, %].
        value: the written value [same unit].
        target_duration_s: d_i from the optimiser [s].
        planned_duration_s: the operation's planned duration at ``value`` [s].
        n_plans: plans used by the refinement.
    """

    operation_id: str
    parameter: str
    reference_value: float
    value: float
    target_duration_s: float
    planned_duration_s: float
    n_plans: int

    @property
    def relative_error(self) -> float:
        return abs(self.planned_duration_s - self.target_duration_s) / self.target_duration_s


@dataclass(frozen=True)
class RetimedProgram:
    """A robot's optimised module.

    Attributes:
        robot: the robot's name in the station.
        program: the original program.
        text: the new module's RAPID text.
        operations: the retimed operations (unchanged ones are not listed).
    """

    robot: str
    program: Program
    text: str
    operations: tuple[RetimedOperation, ...]


def _writable_parameters(op: Operation) -> tuple[str, ...]:
    """The parameters a setting of which the writer can express for ``op``: AccSet around the
    operation cannot change an AccSet inside it, so acc and ramp need an operation without."""
    if any(isinstance(i, AccSet) for i in op.instructions):
        return ("v_tcp", "v_ori")
    return PARAMETERS


def retime_operation(
    robot: str,
    op: Operation,
    signature,
    target_s: float,
    plan: Callable[[Operation, str, float], float],
    refine_tolerance: float = REFINE_TOLERANCE,
    unchanged_tolerance: float = 1e-4,
) -> RetimedOperation | None:
    """The setting that gives ``op`` the duration ``target_s``, or None for "keep the program".

    The signature's inversion (:meth:`sigfit.signature.Signature.setting_for_duration`) names
    the parameter (on an envelope signature: the one that achieved the nearest envelope
    point) and a first value; :func:`refine_setting` re-plans the operation until its planned
    duration is within ``refine_tolerance`` below d_i.

    Raises:
        RetimeError: d_i shorter than the operation's fastest, or no setting within
            :data:`DURATION_TOLERANCE` of it (a step of the planned duration, or slower
            than the slowest setting); the message names robot, operation, RAPID lines,
            target and the best duration reached.
    """
    d_min = float(signature.d_min_s)
    where = f"{robot} {op.describe()}"
    if target_s < d_min * (1.0 - unchanged_tolerance):
        raise RetimeError(
            f"{where}: target {target_s:.4f} s is shorter than the operation's fastest "
            f"d_min = {d_min:.4f} s"
        )
    if target_s <= d_min * (1.0 + unchanged_tolerance):
        return None
    parameter, value0 = signature.setting_for_duration(target_s, _writable_parameters(op))
    ref, lo = op.reference_value(parameter), op.lowest_value(parameter)
    r = refine_setting(
        lambda v: plan(op, parameter, v), float(value0), target_s, lo, ref, refine_tolerance
    )
    error = (r.planned_duration_s - target_s) / target_s
    if abs(error) > DURATION_TOLERANCE:
        if r.planned_duration_s > target_s:
            why = f"even the programmed {parameter} = {format_rapid_number(ref)} plans longer"
        elif r.bracket is None:
            why = f"even the slowest {parameter} = {format_rapid_number(lo)} plans shorter"
        else:
            (v_fast, d_fast), (v_slow, d_slow) = r.bracket
            why = (
                f"the planned duration steps from {d_fast:.4f} s at {parameter} = "
                f"{v_fast:.6g} to {d_slow:.4f} s at {v_slow:.6g}"
            )
        raise RetimeError(
            f"{where}: target {target_s:.4f} s not reached within "
            f"{100 * DURATION_TOLERANCE:g} %: best {r.planned_duration_s:.4f} s "
            f"({100 * error:+.2f} %, {parameter} = {r.value:.6g}, {r.n_plans} plans); {why}"
        )
    return RetimedOperation(
        op.operation_id, parameter, ref, r.value, target_s, r.planned_duration_s, r.n_plans
    )


def retime_program(
    robot: str,
    program: Program,
    durations_s: Mapping[str, float],
    signatures: Mapping[str, object],
    plan: Callable[[Operation, str, float], float],
    *,
    refine_tolerance: float = REFINE_TOLERANCE,
    unchanged_tolerance: float = 1e-4,
) -> RetimedProgram:
    """The module of one robot with the optimised durations written in.

    Args:
        robot: the robot's name.
        program: the parsed original module (with its text).
        durations_s: d_i by move operation id (sigfit ids, ``<module>.op<k>``).
        signatures: the signature by operation id (with ``d_min_s`` and
            ``setting_for_duration``).
        plan: ``plan(operation, parameter, value) -> planned duration [s]`` on the robot
            (e.g. :meth:`sigfit.pipeline.PipelineEvaluator.plan` with its context).
        refine_tolerance: relative duration error at which refining stops.
        unchanged_tolerance: an operation within this relative distance of its d_min keeps
            its programmed setting.

    Raises:
        RetimeError: an operation whose d_i no setting reaches (:func:`retime_operation`);
            StationsError: a setting the writer refuses.
    """
    new_speeds = {}
    accsets: list[tuple[int, int, float, float, float, float]] = []
    retimed = []
    for op in operations(program):
        sig = signatures.get(op.operation_id)
        if op.operation_id not in durations_s or sig is None:
            continue  # fixed duration: nothing to write
        target = float(durations_s[op.operation_id])
        r = retime_operation(robot, op, sig, target, plan, refine_tolerance, unchanged_tolerance)
        if r is None:
            continue
        retimed.append(r)
        instructions, settings = op.with_parameter(r.parameter, r.value)
        if r.parameter in ("v_tcp", "v_ori"):
            for index, ins in zip(op.instruction_indices, instructions, strict=True):
                if (
                    isinstance(ins, MoveInstruction)
                    and ins.speed != program.instructions[index].speed
                ):
                    new_speeds[index] = ins.speed
        else:
            moves = [
                i
                for i in op.instruction_indices
                if isinstance(program.instructions[i], MoveInstruction)
            ]
            accsets.append(
                (
                    moves[0],
                    moves[-1],
                    settings.acc_percent,
                    settings.ramp_percent,
                    op.settings.acc_percent,
                    op.settings.ramp_percent,
                )
            )
    comment = "speeds from esig's energy-optimal station timing (stations/rapid_io/retime.py)"
    text = write_program(program, new_speeds, comment=comment) if new_speeds else program.text
    if accsets:
        text = _insert_accsets(program, text, accsets)
    return RetimedProgram(robot, program, text, tuple(retimed))


def _insert_accsets(program: Program, text: str, accsets) -> str:
    """Insert ``AccSet`` lines around moves of ``text`` (the written module of ``program``).

    The written module has the same moves in the same order, so a move is found by its rank
    among the moves; a move inlined from a PROC has no line of its own and is refused.
    """
    written = parse_module(text, program.path, entry=program.entry)
    rank = {k: r for r, k in enumerate(program.move_indices)}
    moves = written.moves
    lines = text.splitlines(keepends=True)
    edits = []  # (line index, before?, text)
    for first, last, acc, ramp, acc0, ramp0 in accsets:
        m_first, m_last = moves[rank[first]], moves[rank[last]]
        for m in (m_first, m_last):
            if m.inlined_from:
                raise StationsError(
                    f"{m.source}: move inlined from a PROC; AccSet cannot be written around it"
                )
        indent = lines[m_first.source.line - 1][: m_first.source.column - 1]
        edits.append(
            (
                m_first.source.line - 1,
                True,
                f"{indent}AccSet {format_rapid_number(acc)}, {format_rapid_number(ramp)};",
            )
        )
        indent = lines[m_last.source.line - 1][: m_last.source.column - 1]
        edits.append(
            (
                m_last.source.line - 1,
                False,
                f"{indent}AccSet {format_rapid_number(acc0)}, {format_rapid_number(ramp0)};",
            )
        )
    newline = "\r\n" if "\r\n" in text else "\n"
    for line, before, stmt in sorted(edits, key=lambda e: (e[0], not e[1]), reverse=True):
        at = line if before else line + 1
        lines.insert(at, stmt + newline)
    return "".join(lines)


@dataclass(frozen=True)
class DurationCheck:
    """A written operation planned again: its duration against the optimiser's d_i."""

    operation_id: str
    target_duration_s: float
    planned_duration_s: float

    @property
    def relative_error(self) -> float:
        return abs(self.planned_duration_s - self.target_duration_s) / self.target_duration_s


def planned_operation_durations(program: Program, plan_program_ops) -> dict[str, float]:
    """Planned duration of every move operation of ``program`` as written [s].

    ``plan_program_ops(program, ops) -> list of durations`` does the planning (the robot side).
    """
    ops = operations(program)
    return dict(zip((o.operation_id for o in ops), plan_program_ops(program, ops), strict=True))
