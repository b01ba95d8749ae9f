"""solve_bonmin: a BONMIN run that fails without a status is run once more cold, and says so;
failing again it raises (never a traceback from CasADi's stats of an unsolved problem)."""

from __future__ import annotations

import pytest

from stations.errors import SolverSetupError
from stations.optimize.mean import solve_bonmin


class _Opti:
    """CasADi's Opti as solve_bonmin uses it: solve() raises RuntimeError for the first
    ``crashes`` runs and then returns; stats() raises after a crash (no status), as CasADi
    does when the solver failed before returning one."""

    def __init__(self, crashes: int) -> None:
        self.crashes, self.runs, self.setups = crashes, 0, []
        self.debug = "debug view"

    def solver(self, name, plugin_options, options) -> None:
        self.setups.append((name, plugin_options, options))

    def solve(self):
        self.runs += 1
        if self.runs <= self.crashes:
            raise RuntimeError("Error in Opti::solve\n.../bonmin_interface.cpp:480: Uncaught error")
        return "solution"

    def stats(self) -> dict:
        if self.runs <= self.crashes:
            raise RuntimeError('Assertion "solved()" failed')
        return {"return_status": "SUCCESS"}


MINLP = ([False, True], {"warm_start": "optimum", "time_limit": 5.0})


def test_a_solve_that_works_runs_once():
    opti = _Opti(0)
    assert solve_bonmin(opti, MINLP) == ("solution", True, {"return_status": "SUCCESS"}, "")
    assert opti.runs == 1 and opti.setups == []


def test_a_crash_without_status_is_solved_again_cold_and_noted():
    opti = _Opti(1)
    sol, ok, stats, note = solve_bonmin(opti, MINLP)
    assert (sol, ok, stats["return_status"]) == ("solution", True, "SUCCESS") and opti.runs == 2
    ((name, plugin, options),) = opti.setups
    assert name == "bonmin" and plugin["discrete"] == MINLP[0]
    assert options == {**MINLP[1], "warm_start": "none"}
    assert "Uncaught error" in note and "cold" in note


def test_two_crashes_raise_one_line():
    with pytest.raises(SolverSetupError, match="warm and cold: .*Uncaught error"):
        solve_bonmin(_Opti(2), MINLP)
