"""Benchmark: 10⁵ Monte Carlo cycles of Station A (goal: ≤ 1 s).

Station A (assets/stations/station_a, thesis §4.1 type: 4 IRB6640 robots, 90 operations,
4 zones) is loaded from its RAPID modules (the moves are planned on the robot model: about
25 s, not part of the timing). Its welds get the stochastic part of thesis §4.2,
E_i ~ U(1.25, 1.55) s with d_i = 0; the zone orders are the minimum expected makespan's.
Times :func:`stations.model.montecarlo.simulate_makespan` (one array of shape (n_samples,) per
operation, freed after its last successor; :func:`stations.model.schedule.sample_makespans` runs
the same code) and, for comparison, the walk of one (n_samples, n_operations) matrix through
:func:`stations.model.graph.earliest_starts` (what ``sample_makespans`` did before it delegated),
and prints both with the ratio to the 1 s goal.

    /tmp/venv/bin/python scripts/bench_montecarlo.py
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from stations.model.graph import earliest_starts, graph_of, predecessor_lists, topological_order
from stations.model.montecarlo import simulate_makespan
from stations.model.stochastic import UniformDuration
from stations.optimize.cpsat import minimum_makespan_orders
from stations.rapid_io.build import load_rapid_station

N_SAMPLES = 100_000
GOAL_S = 1.0
WELD = UniformDuration(1.25, 1.55)  # thesis §4.2


def best_of(fn, repeats: int = 5) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def matrix_walk_makespans(station, orders, rng: np.random.Generator, n_samples: int) -> np.ndarray:
    """T of every cycle [s] from one (n_samples, n) matrix of D_i = d_i + E_i."""
    n = len(station.operations)
    draws = np.tile(station.deterministic_durations_s(), (n_samples, 1))
    for k, op in enumerate(station.operations):
        if op.stochastic is not None:
            draws[:, k] += op.stochastic.sample(rng, n_samples)
    arcs = station.arcs(orders)
    starts = earliest_starts(topological_order(n, arcs), predecessor_lists(n, arcs), draws)
    return np.max(starts + draws, axis=1)


def main() -> None:
    t0 = time.perf_counter()
    station = load_rapid_station("assets/stations/station_a").station
    ops = tuple(
        dataclasses.replace(op, d_min_s=0.0, stochastic=WELD) if op.kind == "process" else op
        for op in station.operations
    )
    station = dataclasses.replace(station, operations=ops)
    orders = minimum_makespan_orders(station)
    setup = time.perf_counter() - t0
    graph = graph_of(station, orders)
    d = station.deterministic_durations_s()
    parts = [op.stochastic for op in station.operations]
    simulate_makespan(graph, d, parts, 1000, seed=0)  # warm-up
    t_ours = best_of(lambda: simulate_makespan(graph, d, parts, N_SAMPLES, seed=1))
    t_matrix = best_of(
        lambda: matrix_walk_makespans(station, orders, np.random.default_rng(1), N_SAMPLES)
    )
    samples = simulate_makespan(graph, d, parts, N_SAMPLES, seed=1)
    print(
        f"Station A: {len(ops)} operations, {sum(p is not None for p in parts)} stochastic welds, "
        f"{len(station.zones)} zones (setup {setup:.0f} s)\n"
        f"simulate_makespan, {N_SAMPLES} cycles: {t_ours:.3f} s (best of 5); goal {GOAL_S:.1f} s; "
        f"ratio time/goal = {t_ours / GOAL_S:.3f}\n"
        f"matrix walk (graph.earliest_starts), same cycles: {t_matrix:.3f} s; ratio to "
        f"simulate_makespan = {t_matrix / t_ours:.1f}\n"
        f"makespan mean {samples.mean_s:.2f} s, 99.5 % quantile {samples.quantile(0.995):.2f} s"
    )


if __name__ == "__main__":
    main()
