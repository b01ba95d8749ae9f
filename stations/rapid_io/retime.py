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
#: Plans per operation at most: Newton steps that bracket the target (their step doubles
#: each time, so a factor 1e3 of the setting is bracketed within ~6), then secant steps with
#: a bisection at least every second plan (the rest halve a factor-2 bracket ~9 times; a
#: step of the planned duration is named long before that matters, see retime_operation).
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
    up to the small steps a time law still has (robots/motion/MOTION.md). The search starts
    at the signature's inversion ``value0`` and aims at the middle of the accepted window
    [target·(1 − tolerance), target]: Newton steps in (log value, log d), the slope taken from
    the two nearest plans (−1 at first: d ∝ 1/value), doubled while they stay on one side of
    the target, until a faster setting (d <= target) and a slower one (d > target) bracket it;
    then the secant of the bracket's ends, with a bisection whenever the same end was kept
    twice, so that the bracket at least halves every two plans and cannot be lost. It stops
    once the best duration is in the window or the bracket has shrunk onto a step. The
    caller decides whether the result is good enough.

    Args:
        plan: ``plan(value) -> planned duration [s]`` of the operation.
        value0: the first guess; lo, hi: the allowed settings (hi = the programmed one).
        target_s: d_i [s].
        tolerance: stop once target·(1 − tolerance) <= d <= target.
    """
    n = 0
    best: tuple[float, float] | None = None  # (value, d), d <= target, the largest d
    x_lo, x_hi = math.log(lo), math.log(hi)
    log_aim = math.log(target_s * (1.0 - 0.5 * tolerance))

    def planned(x: float, v: float | None = None) -> tuple[float, float]:
        """(x, d) of the setting e^x, or of ``v`` itself (x = log v) where given."""
        nonlocal n, best
        n += 1
        # exp(log lo) can fall an ulp below lo (exp(log 20) = 19.999999999999996, below
        # AccSet's 20 % floor, which MotionSettings refuses): stay within [lo, hi].
        if v is None:
            v = lo if x <= x_lo else hi if x >= x_hi else min(max(math.exp(x), lo), hi)
        d = float(plan(v))
        if d <= target_s and (best is None or d > best[1]):
            best = (v, d)
        return x, d

    def done() -> bool:
        return best is not None and best[1] >= target_s * (1.0 - tolerance)

    # fast: the slowest setting seen with d <= target; slow: the fastest with d > target
    fast: tuple[float, float] | None = None
    slow: tuple[float, float] | None = None
    last: tuple[float, float] | None = None
    kept = ""  # the bracket end the last plan did not replace
    growth = 1.0
    value = min(max(value0, lo), hi) if value0 > 0.0 else hi
    x = math.log(value)
    while n < MAX_REFINE_PLANS:
        # the inversion's own value first, exactly (not e^(log v), an ulp off)
        point = planned(x, value if n == 0 else None)
        if point[1] <= target_s:
            replaced, fast = "fast", point if fast is None or point[0] < fast[0] else fast
        else:
            replaced, slow = "slow", point if slow is None or point[0] > slow[0] else slow
        if done():
            break
        if fast is None and point[0] >= x_hi:
            return Refinement(hi, point[1], n)  # not even the programmed setting is that fast
        if slow is None and point[0] <= x_lo:
            return Refinement(*best, n)  # even the slowest setting is faster than d_i
        if fast is not None and slow is not None:
            width = fast[0] - slow[0]
            if width < _STEP_LOG_WIDTH:
                break  # a step of the planned duration: nothing in between
            f_fast, f_slow = math.log(fast[1]) - log_aim, math.log(slow[1]) - log_aim
            x = fast[0] - f_fast * width / (f_fast - f_slow) if f_slow > f_fast else math.nan
            if kept == ("fast" if replaced == "slow" else "slow") or not (slow[0] < x < fast[0]):
                x = 0.5 * (slow[0] + fast[0])  # the same end kept twice, or off the bracket
            kept = "fast" if replaced == "slow" else "slow"
        else:
            # Newton in (log value, log d): the slope from the last two plans where they
            # differ, else d ∝ 1/value; the step doubles while no bracket is found
            slope = -1.0
            if last is not None and point[0] != last[0] and point[1] != last[1]:
                slope = (math.log(point[1]) - math.log(last[1])) / (point[0] - last[0])
            # falling, and never flatter than d ∝ value^−0.05 (choice: on a flat stretch a
            # vanishing slope would send the step to the range's end; the doubling below
            # still reaches the target from there)
            slope = min(slope, -0.05)
            step = (log_aim - math.log(point[1])) / slope
            if last is not None:
                growth *= 2.0
            x = min(max(point[0] + growth * step, x_lo), x_hi)
        last = point
    bracket = None
    if slow is not None and fast is not None:
        bracket = ((math.exp(fast[0]), fast[1]), (math.exp(slow[0]), slow[1]))
    if best is None:  # every plan slower than d_i, the programmed setting not yet among them
        x, d = planned(x_hi)
        return Refinement(hi, d, n, bracket) if best is None else Refinement(*best, n, bracket)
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
