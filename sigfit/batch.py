"""Batch generation of a signature library: parallel, resumable, the same numbers every time.

The unit of work is one operation × parameter sweep (:func:`run_unit`), deterministic given its
inputs: its seed is ``derive_seed(master seed, robot, operation id, parameter)``, never the
order of execution. Each finished unit is one entry of the batch's journal
(:mod:`sigfit.journal`), which a kill at any instant (SIGKILL included) leaves with whole
entries only. A run with the same arguments (evaluator identity and model hash, program
contents, parameters, points, span, seed, data set, quality bar) reads them back and computes
only what is missing. The library is assembled from the journal in a fixed order and written
atomically at the end (``robots.provenance.atomic_output``); then the journal is removed. An
entry reads back with the numbers that were written, so a resumed run ends with the same
numbers as an uninterrupted one.

:func:`run_batch` reads as check arguments → journal → execute → assemble.

Execution: in-process (``workers=1``), a local pool of worker processes (default,
:mod:`sigfit.pool`: each program's units where it was prepared), or a Dask cluster
(``scheduler=ADDRESS`` or ``"local"``), imported only when asked for (extra ``dask``).
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

from tqdm import tqdm

from robots.errors import RobotsError
from robots.provenance import provenance
from robots.rapid.program import Program
from sigfit.envelope import ENVELOPE, Envelope
from sigfit.errors import FitError, SigfitError, SweepError
from sigfit.evaluator import PointEvaluator, derive_seed
from sigfit.fit import QualityBar, fit_exp2
from sigfit.journal import Journal, JournalEntry
from sigfit.library import SignatureLibrary, SweepNote
from sigfit.operation import PARAMETERS, Operation, operation_info, operations
from sigfit.pool import run_affine
from sigfit.signature import Signature
from sigfit.sweep import sweep_operation

#: Changes whenever a change of the sweep algorithm changes results (invalidates journals).
ALGORITHM_VERSION = 1


@dataclass(frozen=True)
class BatchUnit:
    """One operation × parameter sweep, everything a worker needs (picklable)."""

    key: str
    operation: Operation
    context: object
    parameter: str
    n_points: int
    span: float
    seed: int
    dataset: str
    evaluator: PointEvaluator
    bar: QualityBar | None = None


def run_unit(unit: BatchUnit) -> JournalEntry:
    """Sweep and fit one unit; the result is its journal entry.

    Never raises for bad physics: a setting that the planner or energy chain rejects becomes a
    ``failed`` entry, a sweep that cannot be fitted a ``fit_failed`` one. The fit runs here, in
    the worker, because it costs about as much as a synthetic sweep.
    """
    try:
        sweep = sweep_operation(
            unit.operation,
            unit.evaluator,
            unit.parameter,
            unit.context,
            n_points=unit.n_points,
            span=unit.span,
            seed=unit.seed,
            stop_dataset=unit.dataset,
        )
    except (SigfitError, RobotsError) as e:
        return JournalEntry(unit.key, error=f"{type(e).__name__}: {e}")
    if sweep.status != "ok":
        return JournalEntry(unit.key, sweep)
    try:
        fit = fit_exp2(sweep.durations_s[unit.dataset], sweep.energies_j[unit.dataset], unit.bar)
    except FitError as e:
        return JournalEntry(unit.key, sweep, error=str(e))
    return JournalEntry(unit.key, sweep, fit)


def _prepare(args: tuple) -> tuple:
    """``evaluator.prepare(program, operations)`` as one picklable task."""
    evaluator, program, ops = args
    return tuple(evaluator.prepare(program, ops))


@dataclass(frozen=True)
class BatchResult:
    """What :func:`run_batch` did.

    Attributes:
        library: the library written to ``output``.
        output: its path.
        n_units: operation × parameter sweeps in the batch.
        n_resumed: units read back from the journal of an earlier, interrupted run.
        n_computed: units computed in this run.
        elapsed_s: wall time of this run [s].
        warnings: one line per signature below its quality bar, sweep without signature.
        contexts: by operation id, the evaluator's context of every operation of the
            programs this run prepared (those with units to do; ``evaluator.prepare``): a
            caller that plans the same operations again on the same evaluator (the RAPID
            writer, ``stations.rapid_io.replay``) need not prepare them again.
    """

    library: SignatureLibrary
    output: Path
    n_units: int
    n_resumed: int
    n_computed: int
    elapsed_s: float
    warnings: tuple[str, ...] = field(default_factory=tuple)
    contexts: dict[str, object] = field(default_factory=dict)


def _program_digest(program: Program) -> str:
    # repr of the frozen instruction dataclasses is deterministic and covers every value used.
    text = repr((program.path, program.module_name, program.entry, program.instructions))
    return hashlib.sha256(text.encode()).hexdigest()


def load_program(path: str | os.PathLike) -> Program:
    """Parse a RAPID module with robots.rapid (imported here: sigfit needs it only for files)."""
    from robots import rapid

    return rapid.parse_file(path)


def _exit_with_parent(parent_pid: int) -> None:
    """Pool-worker initializer: leave when the batch process is gone.

    A SIGKILLed parent cannot shut its pool down, and its workers would otherwise wait on the
    task queue forever; a daemon thread notices the re-parenting within a second.
    """
    import threading

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="esig-parent-watch").start()


def _executor(workers: int, scheduler: str, dask_processes: bool):
    """A Dask client's (submit(fn, arg) -> future, iterate-as-completed(futures), close())."""
    try:
        import distributed
    except ImportError as e:
        raise SweepError(
            "a Dask scheduler needs the optional extra: pip install 'esig[dask]'"
        ) from e
    if scheduler == "local":
        cluster = distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=dask_processes,
            dashboard_address=None,
        )
        client = distributed.Client(cluster)
    else:
        cluster, client = None, distributed.Client(scheduler)

    def close() -> None:
        client.close()
        if cluster is not None:
            cluster.close()

    # pure=False: each unit runs once even if two carry equal arguments.
    return (lambda fn, arg: client.submit(fn, arg, pure=False)), distributed.as_completed, close


@dataclass(frozen=True)
class _UnitRef:
    """One unit before its program is prepared: the journal key and what it sweeps."""

    key: str
    program_index: int
    operation: Operation
    parameter: str


@dataclass(frozen=True)
class _Batch:
    """The checked arguments of :func:`run_batch` and the operations of its programs."""

    programs: tuple[Program, ...]
    operations: tuple[tuple[Operation, ...], ...]  # per program
    evaluator: PointEvaluator
    identity: dict  # evaluator.identity(), once
    output: Path
    parameters: tuple[str, ...]
    n_points: int
    span: float
    seed: int
    dataset: str
    bar: QualityBar | None
    workers: int

    @property
    def robot(self) -> str:
        return self.evaluator.robot_name

    def units(self) -> list[_UnitRef]:
        """Every unit, in the fixed order the library is assembled in."""
        return [
            _UnitRef(f"{self.robot}/{op.operation_id}/{parameter}", i, op, parameter)
            for i, ops in enumerate(self.operations)
            for op in ops
            for parameter in self.parameters
        ]

    def unit_seed(self, ref: _UnitRef) -> int:
        return derive_seed(self.seed, self.robot, ref.operation.operation_id, ref.parameter)

    def journal_arguments(self) -> dict:
        """Everything a unit's result depends on: a change starts a new journal."""
        return {
            "algorithm": ALGORITHM_VERSION,
            "evaluator": self.identity,
            "programs": [_program_digest(p) for p in self.programs],
            "parameters": self.parameters,
            "n_points": self.n_points,
            "span": self.span,
            "seed": self.seed,
            "dataset": self.dataset,
            "bar": asdict(self.bar or QualityBar()),
        }


def _check_arguments(
    programs: Sequence[str | os.PathLike | Program],
    evaluator: PointEvaluator,
    output: str | os.PathLike,
    parameters: Sequence[str],
    n_points: int,
    span: float,
    seed: int,
    dataset: str,
    workers: int | None,
    bar: QualityBar | None,
    program_loader: Callable[[str | os.PathLike], Program],
) -> _Batch:
    """The arguments of :func:`run_batch`, checked, with the programs parsed and cut."""
    bad = [p for p in parameters if p not in PARAMETERS]
    if bad or not parameters:
        raise SweepError(f"sweep parameters {list(parameters)}; allowed: {', '.join(PARAMETERS)}")
    if dataset not in evaluator.datasets:
        raise SweepError(
            f"data set {dataset!r} is not produced by the evaluator; it gives "
            f"{', '.join(evaluator.datasets)}"
        )
    if n_points < 4:
        raise SweepError(f"points = {n_points}; a sweep needs >= 4 points for the 4 ψ")
    if not span > 1.0:
        raise SweepError(f"span = {span!r}; must be > 1 (a multiple of the fastest duration)")
    if workers is not None and int(workers) < 1:
        raise SweepError(f"workers = {workers}; must be >= 1")
    output = Path(output)
    if not output.parent.is_dir():
        raise SweepError(f"{output}: directory {output.parent} does not exist")
    if output.is_dir():
        raise SweepError(f"{output}: is a directory; -o takes the library file's path")
    progs = tuple(p if isinstance(p, Program) else program_loader(p) for p in programs)
    modules: dict[str, str] = {}
    for prog in progs:
        if prog.module_name in modules:
            raise SweepError(
                f"{prog.path}: module {prog.module_name} also in "
                f"{modules[prog.module_name]}; operation ids would clash"
            )
        modules[prog.module_name] = prog.path
    return _Batch(
        programs=progs,
        operations=tuple(operations(prog) for prog in progs),
        evaluator=evaluator,
        identity=evaluator.identity(),
        output=output,
        parameters=tuple(dict.fromkeys(parameters)),
        n_points=n_points,
        span=span,
        seed=seed,
        dataset=dataset,
        bar=bar,
        workers=int(workers or os.cpu_count() or 1),
    )


def _execute(
    batch: _Batch,
    todo: Sequence[_UnitRef],
    record: Callable[[JournalEntry], None],
    scheduler: str | None,
    dask_processes: bool,
) -> dict[int, tuple]:
    """Prepare the programs that have units to do, run the units, ``record`` each result;
    the contexts by program index."""
    need = sorted({ref.program_index for ref in todo})

    def prepare_task(i: int) -> tuple:
        return (batch.evaluator, batch.programs[i], batch.operations[i])

    def unit(ref: _UnitRef, context: tuple) -> BatchUnit:
        return BatchUnit(
            key=ref.key,
            operation=ref.operation,
            context=context[ref.operation.index],
            parameter=ref.parameter,
            n_points=batch.n_points,
            span=batch.span,
            seed=batch.unit_seed(ref),
            dataset=batch.dataset,
            evaluator=batch.evaluator,
            bar=batch.bar,
        )

    def units(contexts: dict[int, tuple]) -> list[BatchUnit]:
        return [unit(ref, contexts[ref.program_index]) for ref in todo]

    if not todo:
        return {}
    if batch.workers == 1 and scheduler is None:
        contexts = {i: _prepare(prepare_task(i)) for i in need}
        for u in units(contexts):
            record(run_unit(u))
        return contexts
    if scheduler is None:  # the local pool: a program's units where it was prepared
        prepared = run_affine(
            batch.workers,
            [prepare_task(i) for i in need],
            [sum(_expected_cost(r) for r in todo if r.program_index == i) for i in need],
            _prepare,
            lambda k, context: [unit(r, context) for r in todo if r.program_index == need[k]],
            run_unit,
            _expected_cost,
            record,
            initializer=_exit_with_parent,
            initargs=(os.getpid(),),
        )
        return {need[k]: context for k, context in prepared.items()}
    submit, completed, close = _executor(batch.workers, scheduler, dask_processes)
    try:
        # Preparing (the real robot plans each operation once) runs in the workers too.
        pending = {i: submit(_prepare, prepare_task(i)) for i in need}
        contexts = {i: f.result() for i, f in pending.items()}
        # Longest first, so that the last unit to start is a short one and no worker idles
        # while one long sweep finishes (the journal and the library keep the fixed order).
        futures = [
            submit(run_unit, u) for u in sorted(units(contexts), key=_expected_cost, reverse=True)
        ]
        for fut in completed(futures):
            record(fut.result())
    finally:
        close()
    return contexts


def _expected_cost(unit: BatchUnit) -> float:
    """A unit's expected planning cost, to order the pool's queue (only the order depends on
    it). Estimated from profiles of Station A: a linear move's time law (TOPP-RA, section
    ladders, checks) costs ~10x a joint move's ruckig profile, and a sweep plans each of its
    moves ~15 times whatever the parameter."""
    return sum(1.0 if ins.kind in ("MoveL", "SpotL") else 0.1 for ins in unit.operation.moves)


def _assemble(
    batch: _Batch,
    refs: Sequence[_UnitRef],
    entries: dict[str, JournalEntry],
    envelopes: _Envelopes,
) -> tuple[SignatureLibrary, list[str]]:
    """The library from the journal entries, in the order of ``refs``; one warning line per
    sweep without a signature or signature below its bar."""
    robot, identity = batch.robot, batch.identity
    model_hash = identity.get("model_hash")
    info = {op.operation_id: operation_info(op) for ops in batch.operations for op in ops}
    signatures, notes, lines = [], [], []
    for ref in refs:
        entry, op_id = entries[ref.key], ref.operation.operation_id
        note = functools.partial(SweepNote, robot, op_id, ref.parameter)
        if entry.outcome == "failed":
            notes.append(note("failed", entry.error, info[op_id]))
            lines.append(f"{ref.key}: sweep failed: {entry.error}")
        elif entry.outcome == "insensitive":
            notes.append(note("insensitive", entry.sweep.message, info[op_id], entry.sweep))
            lines.append(f"{ref.key}: no signature, {entry.sweep.message}")
        elif entry.outcome == "fit_failed":
            notes.append(note("failed", f"FitError: {entry.error}", info[op_id], entry.sweep))
            lines.append(f"{ref.key}: fit failed: {entry.error}")
        else:
            sig = Signature.of_fit(
                entry.fit,
                entry.sweep,
                robot,
                batch.dataset,
                info[op_id],
                provenance(
                    model_hash=model_hash,
                    seed=batch.unit_seed(ref),
                    parameter=ref.parameter,
                    dataset=batch.dataset,
                ),
            )
            if sig.quality == "poor":
                lines.append(f"{ref.key}: {sig.message}")
            signatures.append(sig)
    _add_envelopes(batch, envelopes, entries, info, signatures, notes, lines)
    library = SignatureLibrary(
        signatures,
        notes,
        provenance(
            model_hash=model_hash,
            seed=batch.seed,
            robot=robot,
            programs=[p.path for p in batch.programs],
            parameters=list(batch.parameters),
            n_points=batch.n_points,
            span=batch.span,
            dataset=batch.dataset,
            evaluator=identity,
            algorithm=ALGORITHM_VERSION,
        ),
    )
    return library, lines


class _Envelopes:
    """The envelope fit (:mod:`sigfit.envelope`) of every operation with two or more swept
    parameters whose sweeps have energies, made in this process as soon as the operation's
    last unit is in: while the workers sweep on, so that the assembly is left with the fits
    of resumed operations and of the last one only (a fit costs about one synthetic sweep,
    ~20 ms; the 47 of Station A were ~1 s after the pool). Every fit is made from the same
    sweeps in the same order whenever it is made."""

    def __init__(self, batch: _Batch, refs: Sequence[_UnitRef]):
        self._batch = batch
        self._keys: dict[str, list[str]] = {}  # operation id -> its units' keys, in order
        self._operation = {ref.key: ref.operation.operation_id for ref in refs}
        for ref in refs:
            self._keys.setdefault(ref.operation.operation_id, []).append(ref.key)
        self._fits: dict[str, tuple | None] = {}

    def offer(self, key: str, entries: dict[str, JournalEntry]) -> None:
        """Fit the envelope of ``key``'s operation if all of its units are in ``entries``."""
        op_id = self._operation[key]
        if op_id not in self._fits and all(k in entries for k in self._keys[op_id]):
            self._fits[op_id] = self._fit(op_id, entries)

    def operation_ids(self) -> list[str]:
        """The batch's operations, in the order of its units."""
        return list(self._keys)

    def get(self, op_id: str, entries: dict[str, JournalEntry]) -> tuple | None:
        """(envelope, its FitResult or FitError), or None: fewer than two usable sweeps."""
        if op_id not in self._fits:
            self._fits[op_id] = self._fit(op_id, entries)
        return self._fits[op_id]

    def _fit(self, op_id: str, entries: dict[str, JournalEntry]) -> tuple | None:
        batch = self._batch
        if len(batch.parameters) < 2:
            return None
        sweeps = [entries[k].sweep for k in self._keys[op_id]]
        sweeps = [sw for sw in sweeps if sw is not None and sw.status == "ok"]
        if len(sweeps) < 2:
            return None  # one usable sweep is its own envelope
        envelope = Envelope(op_id, batch.dataset, tuple(sweeps))
        try:
            return envelope, fit_exp2(
                envelope.durations_s[batch.dataset], envelope.energies_j[batch.dataset], batch.bar
            )
        except FitError as e:
            return envelope, e


def _add_envelopes(
    batch: _Batch,
    envelopes: _Envelopes,
    entries: dict[str, JournalEntry],
    info: dict[str, dict],
    signatures: list[Signature],
    notes: list[SweepNote],
    lines: list[str],
) -> None:
    """Append the envelope signature of every operation that has one (:class:`_Envelopes`),
    in the operations' order."""
    robot, model_hash = batch.robot, batch.identity.get("model_hash")
    for op_id in envelopes.operation_ids():
        made = envelopes.get(op_id, entries)
        if made is None:
            continue
        envelope, fit = made
        key = f"{robot}/{op_id}/{ENVELOPE}"
        if isinstance(fit, FitError):
            notes.append(
                SweepNote(robot, op_id, ENVELOPE, "failed", f"FitError: {fit}", info[op_id])
            )
            lines.append(f"{key}: fit failed: {fit}")
            continue
        sig = Signature.of_fit(
            fit,
            envelope,
            robot,
            batch.dataset,
            info[op_id],
            provenance(
                model_hash=model_hash,
                parameters=list(envelope.swept_parameters),
                dataset=batch.dataset,
            ),
        )
        if sig.quality == "poor":
            lines.append(f"{key}: {sig.message}")
        signatures.append(sig)


def run_batch(
    programs: Sequence[str | os.PathLike | Program],
    evaluator: PointEvaluator,
    output: str | os.PathLike,
    parameters: Sequence[str] = ("v_tcp",),
    n_points: int = 12,
    span: float = 2.5,
    seed: int = 0,
    dataset: str = "simulated",
    workers: int | None = None,
    scheduler: str | None = None,
    dask_processes: bool = True,
    progress=sys.stderr,
    bar: QualityBar | None = None,
    program_loader: Callable[[str | os.PathLike], Program] = load_program,
) -> BatchResult:
    """Sweep every operation of ``programs`` for every parameter and write a library.

    Args:
        programs: RAPID files (parsed with ``program_loader``) or Program objects.
        evaluator: the robot (:class:`sigfit.pipeline.PipelineEvaluator` for the real one).
        output: the HDF5 library to write; its journal is ``<output>.partial/``.
        parameters: any of ``v_tcp``, ``v_ori``, ``acc``, ``ramp``; with two or more, each
            operation also gets an envelope signature (:mod:`sigfit.envelope`).
        n_points, span: sweep points and target spread (see :func:`sigfit.sweep_operation`).
        seed: master seed.
        dataset: the data set the signatures are fitted on.
        workers: parallel workers (default: the machine's CPU count); 1 runs in-process.
        scheduler: None for the local process pool; ``"local"`` for a local Dask cluster,
            or the address of a Dask scheduler (``tcp://host:8786``).
        dask_processes: for ``scheduler="local"``: worker processes (True) or threads.
        progress: stream for the progress bar (None: silent).
        bar: the fits' quality bar.
        program_loader: how a path becomes a Program.

    Raises:
        SweepError: bad arguments, a missing output directory, or two programs with the same
            module name.
    """
    t_start = time.monotonic()
    batch = _check_arguments(
        programs,
        evaluator,
        output,
        parameters,
        n_points,
        span,
        seed,
        dataset,
        workers,
        bar,
        program_loader,
    )
    journal = Journal(batch.output, batch.journal_arguments()).open()
    refs = batch.units()
    entries = journal.read(ref.key for ref in refs)
    todo = [ref for ref in refs if ref.key not in entries]
    envelopes = _Envelopes(batch, refs)
    with _progress_bar(progress, total=len(refs), done=len(entries)) as progress_bar:

        def record(entry: JournalEntry) -> None:
            entries[entry.key] = journal.record(entry)
            progress_bar.update(1)
            envelopes.offer(entry.key, entries)

        contexts = _execute(batch, todo, record, scheduler, dask_processes)
    library, lines = _assemble(batch, refs, entries, envelopes)
    library.save(batch.output)
    journal.remove()
    return BatchResult(
        library,
        batch.output,
        len(refs),
        len(refs) - len(todo),
        len(todo),
        time.monotonic() - t_start,
        tuple(lines),
        {
            op.operation_id: c
            for i, cs in contexts.items()
            for op, c in zip(batch.operations[i], cs, strict=True)
        },
    )


def _progress_bar(stream, total: int, done: int) -> tqdm:
    """A tqdm bar on ``stream`` (None: none); on a file or pipe one line every 5 s at most."""
    tty = stream is not None and hasattr(stream, "isatty") and stream.isatty()
    return tqdm(
        total=total,
        initial=done,
        desc="signatures",
        unit="sweep",
        file=stream,
        disable=stream is None,
        mininterval=0.1 if tty else 5.0,
        dynamic_ncols=tty,
    )
