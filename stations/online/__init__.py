"""Online re-optimisation (Paper D): a timing controller that re-solves the remaining cycle
while the station runs, and the simulator that runs cycles with it."""

from stations.online.conditional import RemainingMoments, remaining_moments
from stations.online.controller import OnlineTimer, PlannedDuration, ResolveRecord
from stations.online.remaining import build_remaining_problem, solve_remaining
from stations.online.simulator import draw_deviations_s, run_cycles, simulate_cycle

__all__ = [
    "OnlineTimer",
    "PlannedDuration",
    "RemainingMoments",
    "ResolveRecord",
    "build_remaining_problem",
    "draw_deviations_s",
    "remaining_moments",
    "run_cycles",
    "simulate_cycle",
    "solve_remaining",
]
