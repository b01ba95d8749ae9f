"""The batch's local pool (sigfit.pool): programs dealt by cost, every unit run once, a
program's units in the process that prepared it, and an idle worker takes queued units."""

from __future__ import annotations

import os
import time

import numpy as np

from sigfit.pool import deal, run_affine


def test_deal_is_longest_first_to_the_least_loaded():
    """On random costs: every item has a worker, and the loads differ by at most the largest
    item (the list-scheduling bound: the last item went to the least loaded worker)."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        costs = rng.uniform(0.0, 10.0, int(rng.integers(1, 12)))
        workers = int(rng.integers(1, 5))
        owner = deal(costs, workers)
        load = np.bincount(owner, weights=costs, minlength=workers)
        assert len(owner) == len(costs) and set(owner) <= set(range(workers))
        assert load.max() - load.min() <= costs.max() + 1e-12
    assert deal([1.0, 5.0, 2.0], 2) == [1, 0, 1]  # 5 first to worker 0, then 2, then 1


def _prepare(program):
    return (os.getpid(), program)


def _run(unit):
    time.sleep(unit[2])
    return (os.getpid(), unit[0], unit[1])


def test_every_unit_once_where_its_program_was_prepared_unless_taken():
    """Two workers, program 0 with 12 units and program 1 with 2: each unit is recorded exactly
    once; program 1's worker runs its own two and then takes some of program 0's (it has
    nothing else to do), and program 0's worker runs the rest of its own."""
    n_units = {0: 12, 1: 2}
    recorded = []
    prepared = run_affine(
        2,
        [0, 1],
        [12.0, 2.0],
        _prepare,
        lambda i, value: [(i, k, 0.05, value[0]) for k in range(n_units[i])],
        _run,
        lambda unit: 1.0,
        recorded.append,
    )
    assert sorted(prepared) == [0, 1] and prepared[0][0] != prepared[1][0]
    assert sorted((i, k) for _, i, k in recorded) == sorted(
        (i, k) for i in n_units for k in range(n_units[i])
    )
    where = {(i, k): pid for pid, i, k in recorded}
    assert all(where[(1, k)] == prepared[1][0] for k in range(2))
    ran_by_other = [k for k in range(12) if where[(0, k)] == prepared[1][0]]
    assert ran_by_other and len(ran_by_other) < 12
    # a worker runs its own queue longest first and an idle one takes the cheapest: with
    # equal costs, program 0's own worker began with its first units
    assert where[(0, 0)] == prepared[0][0]
