"""Minimum makespan by CP-SAT against the known optima and the hand-written branch and bound."""

from __future__ import annotations

import pytest

from stations.errors import StationsError
from stations.instances.jobshop import (
    FT06,
    FT06_OPTIMUM,
    LA01,
    LA01_OPTIMUM,
    RANDOM_8X8,
    RANDOM_8X8_OPTIMUM,
    jobshop_station,
    parse_jobshop,
)
from stations.instances.orlib import ORLIB_OPTIMA
from stations.instances.random_station import synthetic_station
from stations.optimize import cpsat
from stations.optimize.cpsat import OPTIMALITY_TOLERANCE_S, solve_makespan_cpsat
from stations.optimize.makespan import solve_makespan
from tests.stations.problems import three_robot_station


@pytest.mark.parametrize(
    "text,optimum",
    [(FT06, FT06_OPTIMUM), (LA01, LA01_OPTIMUM), (RANDOM_8X8, RANDOM_8X8_OPTIMUM)],
)
def test_known_jobshop_optima(text, optimum) -> None:
    station = jobshop_station(parse_jobshop(text))
    result = solve_makespan_cpsat(station)
    assert result.status == "optimal"
    assert result.objective == optimum and result.bound == optimum  # integer data: exact
    # The independent evaluator (stations.model.schedule) finds no broken constraint.
    assert result.max_constraint_violation() == 0.0 and result.check().ok
    # Deterministic (interleaved search, fixed seed): the same schedule on a second run.
    assert solve_makespan_cpsat(station).starts_s == result.starts_s


# la02–la05 (10 x 5) and ft10 (10 x 10, open for 26 years; the hand-written branch and bound stops
# at 1125 after 60 s) against their proven optima; la16–la20 are in scripts/bench_cpsat.py.
@pytest.mark.parametrize(
    "name,text,optimum",
    [case for case in ORLIB_OPTIMA if case[0] in ("la02", "la03", "la04", "la05", "ft10")],
    ids=lambda v: v if isinstance(v, str) and len(v) == 4 else "",
)
def test_orlib_optima(name, text, optimum) -> None:
    station = jobshop_station(parse_jobshop(text), name)
    # The limit only guards against a hung solver (ft10 takes ~10–30 s of 2 cores); a result
    # stopped by it fails the status assertion, never passes with a wrong makespan.
    result = solve_makespan_cpsat(station, time_limit_s=600.0)
    assert result.status == "optimal"
    assert result.objective == optimum and result.bound == optimum  # integer data: exact
    assert result.check().ok


def test_blocks_with_precedences_match_branch_and_bound() -> None:
    station = three_robot_station()
    bnb, cp = solve_makespan(station), solve_makespan_cpsat(station)
    # Non-integer durations: CP-SAT's model is rounded down to 1 µs ticks, its zone orders are
    # re-timed exactly; both optima within the optimality tolerance (1 ms) of each other.
    assert cp.status == bnb.status == "optimal"
    assert cp.objective == pytest.approx(bnb.objective, abs=OPTIMALITY_TOLERANCE_S)
    assert cp.bound <= bnb.objective + 1e-9  # a valid lower bound on the true optimum
    assert cp.check().ok


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_seeded_stations_match_branch_and_bound(seed) -> None:
    # Welding-like stations (4 robots x 5 operations, 4 zones, real durations): two independent
    # exact methods, one optimum (1 ms: the tick rounding of CP-SAT's model, re-timed exactly).
    station = synthetic_station(seed, n_robots=4, n_operations=20)
    bnb, cp = solve_makespan(station), solve_makespan_cpsat(station)
    assert bnb.status == "optimal" and cp.status == "optimal"
    assert cp.objective == pytest.approx(bnb.objective, abs=OPTIMALITY_TOLERANCE_S)
    assert cp.bound <= bnb.objective + 1e-9 <= cp.objective + OPTIMALITY_TOLERANCE_S + 1e-9
    assert cp.check().ok


def test_time_limit_and_bad_arguments() -> None:
    station = jobshop_station(parse_jobshop(LA01))
    # Cut short, CP-SAT either has no schedule yet (one-line error) or has one with a bound.
    for limit in (1e-3, 0.05):
        try:
            result = solve_makespan_cpsat(station, time_limit_s=limit)
        except StationsError as e:
            assert "no schedule within" in str(e) and "\n" not in str(e)
            continue
        assert result.bound <= LA01_OPTIMUM <= result.objective
        assert (result.status == "optimal") == (result.objective == result.bound)
    with pytest.raises(StationsError, match="time_limit_s"):
        solve_makespan_cpsat(station, time_limit_s=0.0)


@pytest.mark.parametrize("budget_s", [0.0, 0.05, 10.0])
def test_portfolio_proves_la02_whoever_finds_it(monkeypatch, budget_s) -> None:
    # Method makespan runs the branch and bound for PORTFOLIO_BNB_S, then CP-SAT. With no
    # budget (the branch and bound finds nothing), a tiny one (found, not proven) and a large one
    # (proven by the branch and bound, ~1-4 s) the result is la02's proven optimum 655, its bound
    # the same (integer data: exact) and its schedule passes the independent evaluator.
    monkeypatch.setattr(cpsat, "PORTFOLIO_BNB_S", budget_s)
    name, text, optimum = next(case for case in ORLIB_OPTIMA if case[0] == "la02")
    result = cpsat.solve_minimum_makespan(jobshop_station(parse_jobshop(text), name))
    assert result.method == "makespan" and result.status == "optimal"
    assert result.objective == optimum and result.bound == optimum
    assert result.check().ok
    if budget_s == 0.0:  # the branch and bound had no time: CP-SAT found it
        assert result.details["solver"] == "cp-sat"


def test_portfolio_bound_never_above_objective() -> None:
    # Stopped early on ft10 (optimum 930): a feasible schedule, a bound from whichever solver
    # proved more, bound <= optimum <= objective, and the status says it was not proven.
    name, text, optimum = next(case for case in ORLIB_OPTIMA if case[0] == "ft10")
    result = cpsat.solve_minimum_makespan(
        jobshop_station(parse_jobshop(text), name), time_limit_s=1.5
    )
    assert result.check().ok
    assert result.bound <= optimum <= result.objective
    assert result.status == ("optimal" if result.bound == result.objective else "limit")
