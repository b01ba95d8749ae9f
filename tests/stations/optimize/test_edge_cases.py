"""Optimiser edge cases: empty and signature-less stations, overflowing signatures, a BONMIN
limit, chance-constrained checks and JSON output; each a result that holds or one error."""

from __future__ import annotations

import json

import pytest

from stations.commands.optimize import finite_json
from stations.errors import StationsError
from stations.instances.random_station import synthetic_station
from stations.methods import optimize
from stations.model.energy import Exp2Signature
from stations.model.station import Operation, Station
from stations.model.stochastic import stochastic_from_dict
from stations.optimize.mean import solve_mean
from stations.optimize.result import CHECK_TOLERANCE_S
from tests.stations.problems import shared_zone_station


def station_with(signature: Exp2Signature | None, deadline_s: float = 10.0) -> Station:
    ops = (Operation("a", "R1", "move", 1.0, signature=signature),)
    return Station("s", deadline_s, 0.9, ("R1",), (), ops)


def test_an_empty_station_is_refused_at_construction():
    with pytest.raises(StationsError, match="operations: empty"):
        Station("s", 10.0, 0.9, ("R1",), (), ())


def test_a_signature_that_overflows_on_its_range_names_the_operation():
    # e^(800 s⁻¹ · 1 s) is beyond the float range already at d_min
    with pytest.raises(StationsError, match=r"operations\[0\] 'a': signature overflows at d = 1 s"):
        station_with(Exp2Signature((1e3, 800.0, 1.0, -1.0)))


def test_a_signature_finite_to_the_station_deadline_but_not_to_a_later_one():
    # g(10 s) = e^(70·10) ≈ 1e304 J is finite; at 20 s it overflows
    station = station_with(Exp2Signature((1.0, 70.0, 1.0, -1.0)))
    for method in ("timing", "mean", "normal"):
        with pytest.raises(StationsError, match="signature overflows at d = 20 s"):
            optimize(station, method, deadline_s=20.0)


def test_no_signature_means_no_energy_to_optimise_but_a_makespan():
    station = station_with(None)
    for method in ("timing", "mean"):
        with pytest.raises(StationsError, match="no operation has an energy signature"):
            optimize(station, method)
    assert optimize(station, "makespan").objective == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("time_limit_s", [1e-3, 0.3, 600.0])
def test_a_mean_result_is_as_feasible_as_its_status_claims(time_limit_s):
    station = synthetic_station(3, n_robots=3, n_operations=16, n_zones=2)
    # 1 ms is far below what BONMIN needs for this station's zone-order binaries; 0.3 s may
    # stop it with an incumbent; 600 s lets it finish
    result = solve_mean(station, time_limit_s=time_limit_s)
    check = result.check()
    assert check.tolerance_s == CHECK_TOLERANCE_S
    # "optimal" and "limit" promise a feasible schedule: restored exactly (earliest starts,
    # the deadline to rounding of sums, 1e-12 · t_d); anything else must say "error"
    assert check.ok == (result.status in ("optimal", "limit")), (result.status, check.summary())
    if check.ok:
        assert result.makespan_s <= station.deadline_s * (1 + 1e-12)
    # the JSON of a result with bound = -inf is strict RFC 8259
    text = json.dumps(finite_json(result.to_json_dict()), allow_nan=False)
    assert (json.loads(text)["bound"] is None) == (result.status != "optimal")


def test_a_chance_constrained_result_is_checked_by_its_monte_carlo_not_by_the_mean_deadline():
    station = shared_zone_station()
    stochastic = Station(
        station.name,
        station.deadline_s,
        0.3,
        station.robots,
        station.zones,
        tuple(
            Operation(
                op.id,
                op.robot,
                op.kind,
                op.d_min_s,
                d_max_s=op.d_max_s,
                signature=op.signature,
                zones=op.zones,
                stochastic=None
                if op.kind == "move"
                else stochastic_from_dict({"dist": "uniform", "low": 0.0, "high": 1.5}),
            )
            for op in station.operations
        ),
        station.precedences,
    )
    result = optimize(stochastic, "normal", gamma=0.3, mc_samples=20_000)
    assert result.is_chance_constrained
    assert result.check().ok  # precedences and zones exact; the deadline is not a hard bound
    lo, hi = result.details["mc_interval"]
    # Wilson 95 % interval of 20 000 cycles: a γ the optimum meets lies at or below its top
    assert result.meets_chance_constraint() is (hi >= 0.3)
    assert result.meets_chance_constraint()


def test_finite_json_replaces_every_non_finite_float():
    value = {"a": float("inf"), "b": [1.0, float("-inf"), {"c": float("nan")}], "d": "inf"}
    assert finite_json(value) == {"a": None, "b": [1.0, None, {"c": None}], "d": "inf"}
