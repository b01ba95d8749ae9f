"""Small stochastic stations for the online controller's tests (solves of ~1 ms)."""

from __future__ import annotations

import dataclasses

import numpy as np

from stations.apps.paper_b import initial_deadline_s
from stations.model.energy import Exp2Signature
from stations.model.station import Operation, Station
from stations.model.stochastic import NormalDuration, UniformDuration

#: g(1 s) = 3.3 kJ falling to its minimum near 2 s (the shape of thesis Fig. 3.1), valid 1–2 s.
SIG = Exp2Signature((3000.0 * np.exp(2.0), -2.0, 300.0 * np.exp(-0.5), 0.5), 1.0, 2.0)
WELD = UniformDuration(1.25, 1.55)  # thesis §4.2
MOVE = NormalDuration(0.0, 0.05)  # 50 ms on a 1 s move, as stations.apps.paper_d


def two_robot_station(deadline_offset_s: float = 0.5, gamma: float = 0.9) -> Station:
    """Two robots, each move-weld-move-weld-move, one zone held over the second weld pair.

    The deadline is t_d,0 + offset, t_d,0 the 99.5 % quantile of the unoptimised makespan.
    """
    ops = []
    for r in ("R1", "R2"):
        for k in range(3):
            zone = ("Z",) if (r == "R1" and k == 1) or (r == "R2" and k == 2) else ()
            ops.append(Operation(f"{r}_m{k}", r, "move", 1.0, None, SIG, zone, MOVE))
            if k < 2:
                wz = ("Z",) if (r == "R1" and k == 1) or (r == "R2" and k == 1) else ()
                ops.append(Operation(f"{r}_w{k}", r, "process", 0.0, None, None, wz, WELD))
    station = Station("two-robots", 100.0, gamma, ("R1", "R2"), ("Z",), tuple(ops))
    return station.with_deadline(initial_deadline_s(station, 50_000, 0) + deadline_offset_s)


def deterministic(station: Station) -> Station:
    """The same station with every stochastic part replaced by its mean (variance 0)."""
    ops = [
        dataclasses.replace(op, stochastic=None, d_min_s=op.d_min_s + op.mean_extra_s)
        if op.stochastic is not None and not op.is_timed
        else dataclasses.replace(op, stochastic=None)
        for op in station.operations
    ]
    return dataclasses.replace(station, operations=tuple(ops))
