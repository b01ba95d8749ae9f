"""Tiny canonical stations with known optima, shared by the optimiser tests.

Job-shop instances (ft06, la01, a seeded 8x8) live in :mod:`stations.instances.jobshop` with
their sources, and tests and benchmarks import them from there; here are the energy problems
whose optima are computed independently.
"""

from __future__ import annotations

import itertools

from scipy.optimize import brentq

from robots.assets import ASSETS_DIR
from stations.model.energy import Exp2Signature
from stations.model.station import Operation, Station


# ---------------------------------------------------------------------------- energy problems
def chain_signatures() -> list[Exp2Signature]:
    """Four convex signatures with different shapes (decay + slow rise), d in seconds."""
    return [
        Exp2Signature((400.0, -1.5, 20.0, 0.10)),
        Exp2Signature((900.0, -2.0, 5.0, 0.30)),
        Exp2Signature((250.0, -0.8, 40.0, 0.05)),
        Exp2Signature((600.0, -1.2, 0.0, 0.00)),  # ψ3 = 0: monotone decreasing energy
    ]


#: The synthetic stochastic stations B1–B3 (assets/stations/paper_b.md): small fixtures with
#: known properties (Paper B's experiment runs on the physics ones, station_b1..3.json).
SYNTHETIC_B_PATHS = tuple(ASSETS_DIR / "stations" / f"b{k}.json" for k in (1, 2, 3))

CHAIN_D_MIN_S = (0.8, 0.5, 1.2, 0.7)
CHAIN_D_MAX_S = (3.0, 2.0, 4.0, 1.6)
CHAIN_PROCESS_S = 1.0  # a fixed weld between the second and third move


def chain_station(deadline_s: float) -> Station:
    """One robot: move, move, weld (fixed 1 s), move, move; the deadline binds the chain."""
    sigs = chain_signatures()
    ops = [
        Operation("m1", "R1", "move", CHAIN_D_MIN_S[0], CHAIN_D_MAX_S[0], sigs[0]),
        Operation("m2", "R1", "move", CHAIN_D_MIN_S[1], CHAIN_D_MAX_S[1], sigs[1]),
        Operation("w", "R1", "process", CHAIN_PROCESS_S),
        Operation("m3", "R1", "move", CHAIN_D_MIN_S[2], CHAIN_D_MAX_S[2], sigs[2]),
        Operation("m4", "R1", "move", CHAIN_D_MIN_S[3], CHAIN_D_MAX_S[3], sigs[3]),
    ]
    return Station("chain", deadline_s, 1.0, ("R1",), (), tuple(ops))


def kkt_chain_durations(deadline_s: float) -> dict[str, float]:
    """The chain's optimum from its KKT conditions, without any NLP solver.

    With one chain, Σ d_i = t_d − weld when the deadline binds, and stationarity gives
    g_i'(d_i) = −λ for each d_i inside its bounds (clipped otherwise). g_i' is increasing
    (g_i convex), so d_i(λ) is found by brentq on g_i' + λ, and λ by brentq on the sum.
    """
    sigs = chain_signatures()

    def d_of(k: int, lam: float) -> float:
        lo, hi = CHAIN_D_MIN_S[k], CHAIN_D_MAX_S[k]
        f = lambda d: float(sigs[k].denergy_dd(d)) + lam  # noqa: E731
        if f(lo) >= 0:
            return lo
        if f(hi) <= 0:
            return hi
        return brentq(f, lo, hi, xtol=1e-14)

    budget = deadline_s - CHAIN_PROCESS_S
    total = lambda lam: sum(d_of(k, lam) for k in range(4)) - budget  # noqa: E731
    if total(0.0) <= 0:  # deadline not binding: every move at its own minimum
        lam = 0.0
    else:
        lam = brentq(total, 0.0, 1e6, xtol=1e-13)
    return {f"m{k + 1}": d_of(k, lam) for k in range(4)}


def shared_zone_station(deadline_s: float = 9.0) -> Station:
    """Two robots, one shared zone held over a move-weld-move block by each.

    Both orders are feasible at this deadline and give different energies, so the mean
    method must pick the better one.
    """
    sig = lambda a, b: Exp2Signature((a, -b, 2.0, 0.15))  # noqa: E731
    ops = [
        Operation("a1", "R1", "move", 1.0, 3.0, sig(300.0, 1.2)),
        Operation("a2", "R1", "move", 0.8, 2.5, sig(500.0, 1.6), zones=("Z",)),
        Operation("a3", "R1", "process", 1.5, zones=("Z",)),
        Operation("a4", "R1", "move", 0.7, 2.5, sig(400.0, 1.4)),
        Operation("b1", "R2", "move", 0.6, 2.5, sig(350.0, 1.5)),
        Operation("b2", "R2", "process", 2.0, zones=("Z",)),
        Operation("b3", "R2", "move", 1.2, 3.5, sig(800.0, 1.1), zones=("Z",)),
        Operation("b4", "R2", "move", 0.9, 3.0, sig(450.0, 1.3)),
    ]
    return Station("shared-zone", deadline_s, 1.0, ("R1", "R2"), ("Z",), tuple(ops))


def three_robot_station(deadline_s: float = 11.0) -> Station:
    """Three robots, two zones, a precedence across robots: 3 + 2 blocks, several orders."""
    sig = lambda a, b, c: Exp2Signature((a, -b, c, 0.12))  # noqa: E731
    ops = [
        Operation("a1", "R1", "move", 1.0, 3.0, sig(300.0, 1.2, 3.0), zones=("Z1",)),
        Operation("a2", "R1", "process", 1.0, zones=("Z1",)),
        Operation("a3", "R1", "move", 0.8, 2.5, sig(500.0, 1.6, 1.0)),
        Operation("a4", "R1", "move", 1.1, 3.0, sig(200.0, 0.9, 2.0), zones=("Z2",)),
        Operation("b1", "R2", "move", 0.6, 2.5, sig(350.0, 1.5, 2.0)),
        Operation("b2", "R2", "process", 1.5, zones=("Z1",)),
        Operation("b3", "R2", "move", 1.2, 3.5, sig(800.0, 1.1, 4.0)),
        Operation("b4", "R2", "move", 0.9, 3.0, sig(450.0, 1.3, 1.0), zones=("Z2",)),
        Operation("c1", "R3", "move", 0.7, 2.5, sig(420.0, 1.4, 2.0), zones=("Z1",)),
        Operation("c2", "R3", "process", 0.9),
        Operation("c3", "R3", "move", 1.3, 3.0, sig(380.0, 1.0, 3.0)),
    ]
    return Station(
        "three-robots",
        deadline_s,
        1.0,
        ("R1", "R2", "R3"),
        ("Z1", "Z2"),
        tuple(ops),
        precedences=(("c2", "b3"),),
    )


def all_zone_orders(station: Station):
    """Every combination of block permutations over the zones, acyclic or not (unlike
    :func:`stations.model.graph.all_zone_orders`): brute-force references stay independent
    of the code they check."""
    zones = [z for z, bs in station.blocks_by_zone.items() if len(bs) > 1]
    perms = [
        list(itertools.permutations([b.key for b in station.blocks_by_zone[z]])) for z in zones
    ]
    for combo in itertools.product(*perms):
        yield dict(zip(zones, combo, strict=True))
