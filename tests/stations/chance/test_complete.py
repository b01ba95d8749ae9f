"""The complete method's MINLP: with its binaries fixed it is the normal method's problem."""

from __future__ import annotations

import numpy as np
import pytest

from stations.chance.complete import build_complete, zone_orders_from_binaries
from stations.chance.methods import solve_mean_normal, solve_normal
from stations.formats.station_file import load_station
from tests.stations.problems import SYNTHETIC_B_PATHS


@pytest.mark.parametrize("tail", ["product", "clark"])
def test_fixed_binaries_reproduce_the_normal_method(tail):
    # The MINLP writes the recursion as equality constraints with switchable zone arcs; the
    # normal method builds it as one expression on the DAG of fixed orders. Fixing the
    # binaries to an order must give the same optimum: energy to 1e-6 relative (two IPOPT
    # runs at tol 1e-9 on differently scaled problems), binaries mapping back to the order.
    station = load_station(SYNTHETIC_B_PATHS[0])
    t_d = station.deadline_s + 1.0
    start = solve_mean_normal(station, gamma=0.99, deadline_s=t_d, tail=tail, mc_samples=0)
    problem = build_complete(station, 0.99, t_d, start.durations_s, start.zone_orders, tail)
    y0 = np.atleast_1d(problem.opti.debug.value(problem.binaries, problem.opti.initial()))
    assert zone_orders_from_binaries(problem, y0) == dict(start.zone_orders)
    problem.opti.subject_to(problem.binaries == y0)
    problem.opti.solver(
        "ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-9}
    )
    sol = problem.opti.solve()
    d = np.atleast_1d(sol.value(problem.durations))
    durations = dict(start.durations_s)
    for j, k in enumerate(problem.timed):
        durations[station.operations[k].id] = float(d[j])
    reference = solve_normal(
        station, start.zone_orders, gamma=0.99, deadline_s=t_d, tail=tail, mc_samples=0
    )
    assert station.energy_j(durations) == pytest.approx(reference.objective, rel=1e-6)
