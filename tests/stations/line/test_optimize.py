"""Line optimisation (thesis §3.4, L293–L299): the γ_z split, its Monte Carlo check, and the
station that cannot be optimised."""

from __future__ import annotations

import math

import pytest

from stations.commands.line import CLEANING_CHOICES, SPLIT_CHOICES
from stations.errors import StationsError
from stations.line.optimize import (
    CLEANING_MODELS,
    SPLITS,
    default_plan,
    energy_split_step,
    even_split,
    optimise_line,
    optimise_station,
)
from stations.methods import METHODS
from stations.model.montecarlo import simulate_station
from tests.stations.line.conftest import chain_line

CYCLES = 100_000


@pytest.mark.parametrize("split", ["even", "energy"])
def test_split_meets_bonferroni_and_the_line_meets_gamma(three_station_line, split):
    line = three_station_line
    res = optimise_line(line, split=split, n_cycles=CYCLES, seed=3)
    eps = sum(1.0 - p.gamma for p in res.plans)
    # Bonferroni (L297) by construction, to rounding of three numbers near 1
    assert 1.0 - eps >= line.gamma - 1e-12
    assert all(p.status == "optimal" for p in res.plans)
    assert res.relative_energy < 0.99  # every station had slack to spend
    # The line meets its aim with probability >= gamma: the Monte Carlo estimate over 1e5
    # cycles (Wilson half-width about 0.0006 at 0.99) may fall at most 0.005 below gamma,
    # the allowance for the normal approximation of each station
    assert res.aim["optimised"].probability >= line.gamma - 0.005


def test_station_that_already_misses_its_deadline_saves_nothing():
    # set-up 4.0 s + fastest makespan 4.3 s > t_aim 8 s: it misses even at its fastest
    line = chain_line((1.2, 4.0))
    res = optimise_line(line, n_cycles=20_000, seed=1)
    late = res.plans[1]
    assert late.status == "infeasible"
    assert late.energy_j == late.default_energy_j
    assert dict(late.durations_s) == {}
    assert res.plans[0].relative_energy < 1.0
    # and the line cannot meet its aim: station 2 alone misses most cycles
    assert res.aim["optimised"].upper < 0.5


def test_multiplier_is_the_marginal_energy_of_the_chance_constraint(three_station_line):
    ls = three_station_line.stations[0]
    t_d = three_station_line.aim_s
    d = default_plan(ls, t_d, 0.99)
    lo, hi = (optimise_station(ls, t_d, g, "makespan+normal", d) for g in (0.99, 0.995))
    fd = (hi.energy_j - lo.energy_j) / (math.log(0.995) - math.log(0.99))
    assert lo.multiplier_j > 0 and hi.multiplier_j > 0
    # E(log γ) is smooth and convex here, so the secant lies between the end slopes; 5 %
    # either side allows for IPOPT's tolerance on the two optima
    assert min(lo.multiplier_j, hi.multiplier_j) * 0.95 <= fd
    assert fd <= max(lo.multiplier_j, hi.multiplier_j) * 1.05


def test_energy_split_saves_more_than_the_even_split():
    # one station with much slack, one with little: the even split wastes miss probability
    # on the slack station, whose constraint is cheap
    line = chain_line((3.4, 1.0), gamma=0.98)
    even = optimise_line(line, split="even", n_cycles=20_000, seed=2)
    energy = optimise_line(line, split="energy", n_cycles=20_000, seed=2)
    assert energy.energy_j < even.energy_j - 1e-6 * even.energy_j
    gammas = [p.gamma for p in energy.plans]
    assert gammas != list(even_split(0.98, 2))
    assert 1.0 - sum(1 - g for g in gammas) >= 0.98 - 1e-12


def test_energy_split_step_keeps_the_total_miss_probability(three_station_line):
    res = optimise_line(three_station_line, n_cycles=2_000, seed=0)
    nxt = energy_split_step(res.plans, 0.99)
    # Σ ε_z = ε to rounding of a few doubles
    assert sum(1.0 - g for g in nxt) == pytest.approx(0.01, rel=1e-12)
    assert all(g < 1.0 for g in nxt)


def test_policy_deadline_is_raised_by_what_the_policy_gains(three_station_line):
    p0 = optimise_line(three_station_line, policy=0, n_cycles=20_000, seed=4)
    p2 = optimise_line(three_station_line, policy=2, n_cycles=20_000, seed=4)
    gain = p0.runs["default_p0"].mean_s - p0.runs["default_p2"].mean_s
    assert p0.deadline_s == three_station_line.aim_s
    assert p2.deadline_s == pytest.approx(three_station_line.aim_s + gain, abs=1e-12)
    assert p2.energy_j <= p0.energy_j  # a later deadline never costs energy


def test_cleaning_bound_keeps_the_chance_constraint_the_normal_form_misses():
    """A 0.5 s cleaning jump with probability 0.05: the normal approximation alone times the
    station to miss far more often than 1 − γ_z; the bound of cleaning_bounds meets γ_z."""
    ls = chain_line((2.0,), gamma=0.997).stations[0]
    view = ls.line_view(8.0, 0.997)
    bare = METHODS["makespan+normal"](view, deadline_s=8.0, gamma=0.997, mc_samples=0)
    plan = optimise_station(ls, 8.0, 0.997, "makespan+normal", default_plan(ls, 8.0, 0.997))
    p_bare = simulate_station(view, bare.zone_orders, bare.durations_s, 200_000, 1)
    p_plan = simulate_station(view, plan.zone_orders, plan.durations_s, 200_000, 1)
    # 2e5 cycles: Wilson half-width below 0.0007 at 0.98 and 0.0001 near 1
    assert p_bare.probability_within(8.0).upper < 0.997 - 0.01
    assert p_plan.probability_within(8.0).lower >= 0.997
    assert plan.energy_j > bare.energy_j  # the bound costs energy: it is conservative


def test_normal_cleaning_is_the_thesis_s_approximation_and_its_misses_show_in_simulation():
    """cleaning="normal" (L141) times the station as the bare Chapter 3 method does, jumps by
    their mean and variance; the line's simulation of that timing (L404) shows the misses."""
    line = chain_line((2.0,), gamma=0.997)
    ls = line.stations[0]
    view = ls.line_view(8.0, 0.997)
    bare = METHODS["makespan+normal"](view, deadline_s=8.0, gamma=0.997, mc_samples=0)
    d = default_plan(ls, 8.0, 0.997)
    plan = optimise_station(ls, 8.0, 0.997, "makespan+normal", d, cleaning="normal")
    # the same solve of the same problem: identical to solver round-off
    assert plan.energy_j == pytest.approx(bare.energy_j, rel=1e-9)
    res = optimise_line(line, cleaning="normal", n_cycles=CYCLES, seed=2)
    assert res.cleaning == "normal"
    # 1e5 cycles: Wilson half-width about 0.001 at 0.98; the jump of probability 0.05 beyond
    # the normal's margin makes the line miss its aim in about 2 % of cycles, not 0.3 %
    assert res.aim["optimised"].upper < 0.997 - 0.005
    bounded = optimise_line(line, n_cycles=CYCLES, seed=2)
    assert bounded.aim["optimised"].lower >= 0.997 - 0.005
    assert res.energy_j < bounded.energy_j  # the approximation spends the bound's margin


def test_unknown_cleaning_model_is_an_error():
    with pytest.raises(StationsError, match="cleaning: 'exact' is not one of normal, bounded"):
        optimise_line(chain_line((2.0,)), cleaning="exact", n_cycles=10)


def test_cli_split_names_are_the_library_s():
    # the CLI keeps its own copy so that `esig --help` loads no solver
    assert SPLIT_CHOICES == SPLITS
    assert sorted(CLEANING_CHOICES) == sorted(CLEANING_MODELS)
