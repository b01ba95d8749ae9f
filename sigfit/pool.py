"""The batch's local process pool: each worker process prepares some of the programs and then
sweeps their units first, taking another worker's units only when it has none of its own.

Why not a plain ``ProcessPoolExecutor``: preparing a program plans each of its operations at
the program's own settings (``PipelineEvaluator.prepare``), and those plans are the first point
of both of the operation's sweeps, kept in the process that made them. A shared queue sends
a unit to whichever worker is free, so about half of them met their plans in the other
process and planned them again. Here the programs are dealt to the workers by expected cost
(longest first, each to the least loaded), a worker's units run longest first, and a worker
whose queue is empty takes the cheapest unit of the worker with the most work left (so no
worker idles while another has queued units). Only the placement depends on this: a unit's
result is a function of its inputs.

One single-process executor per worker, one task in flight on each: the next task is chosen
when the last one returns (a unit takes ~0.1-1 s on Station A; the hand-over, a pickled
unit and result through a pipe, is estimated at well under 1 % of that).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait


def deal(costs: Sequence[float], workers: int) -> list[int]:
    """The worker of each item: longest first, each to the worker with the least so far
    (ties to the lowest index)."""
    load = [0.0] * workers
    owner = [0] * len(costs)
    for i in sorted(range(len(costs)), key=lambda k: (-costs[k], k)):
        w = min(range(workers), key=lambda j: (load[j], j))
        owner[i] = w
        load[w] += costs[i]
    return owner


def run_affine(
    workers: int,
    programs: Sequence[object],
    program_costs: Sequence[float],
    prepare: Callable[[object], object],
    units_of: Callable[[int, object], list],
    run: Callable[[object], object],
    cost: Callable[[object], float],
    record: Callable[[object], None],
    initializer: Callable | None = None,
    initargs: tuple = (),
) -> dict[int, object]:
    """Prepare each of ``programs`` (``prepare(program)``; both picklable) and run their units
    (``units_of(index, prepared value)``, built here once the program is prepared; ``run(unit)``)
    on ``workers`` processes; ``record`` gets each unit's result as it arrives. Programs are
    dealt by ``program_costs``, a worker's queue runs longest ``cost`` first.

    Returns:
        The prepared value of each program, by index.
    """
    owner = deal(program_costs, workers)
    pools = [
        ProcessPoolExecutor(max_workers=1, initializer=initializer, initargs=initargs)
        for _ in range(workers)
    ]
    to_prepare = {w: [i for i in range(len(programs)) if owner[i] == w] for w in range(workers)}
    queued: dict[int, list] = {w: [] for w in range(workers)}  # longest first
    prepared: dict[int, object] = {}
    flight: dict[Future, tuple[int, int | None]] = {}  # -> (worker, program prepared or None)

    def start(w: int) -> None:
        """Give idle worker ``w`` its next task: its next program to prepare, else its
        longest queued unit, else the cheapest unit of the worker with the most queued."""
        if to_prepare[w]:
            i = to_prepare[w].pop(0)
            flight[pools[w].submit(prepare, programs[i])] = (w, i)
            return
        if queued[w]:
            unit = queued[w].pop(0)
        else:
            left = {v: sum(cost(u) for u in queued[v]) for v in range(workers) if queued[v]}
            if not left:
                return
            unit = queued[max(left, key=lambda v: (left[v], -v))].pop()
        flight[pools[w].submit(run, unit)] = (w, None)

    try:
        for w in range(workers):
            start(w)
        while flight:
            done, _ = wait(list(flight), return_when=FIRST_COMPLETED)
            results = []
            for fut in done:
                w, i = flight.pop(fut)
                if i is None:
                    results.append(fut.result())
                else:
                    prepared[i] = fut.result()
                    queued[w] = sorted(queued[w] + units_of(i, prepared[i]), key=cost, reverse=True)
            # the idle workers get their next task before the results are recorded (the
            # journal's fsynced write), so that they do not wait for the disk
            busy = {v for v, _ in flight.values()}
            for w in range(workers):
                if w not in busy:
                    start(w)
            for result in results:
                record(result)
    finally:
        for p in pools:
            p.shutdown(wait=True, cancel_futures=True)
    return prepared
