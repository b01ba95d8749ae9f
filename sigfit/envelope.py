"""The lower envelope of one operation's sweeps over several parameters (thesis L225).

The thesis varied v, ω, acc and jerk per operation and found that the best parameter varies
between operations (L225, L551). For the optimiser only the cheapest way to give an operation
a duration d matters, so its signature is fitted on the lower envelope of its sweeps over the
parameters: the points (d, E) of parameter p such that no other parameter q whose sweep
reaches d is cheaper there, E_q(d) (linear between q's points) >= E. A parameter's own points
are never compared with each other: its sweep runs past its energy minimum, and those points
give g(d) its convex rise (as for a single-parameter signature, which is its own envelope).
Every envelope point keeps the parameter and the value that achieved it, so the inversion
d → (parameter, value) can name the setting the writer emits.

Past the envelope's energy minimum only the points of the minimum's own parameter are kept,
all of them (whether or not another parameter is cheaper there), when the minimum is a
slowed-down point, more than :data:`sigfit.sweep.FLAT_FRACTION` slower than the fastest
(when the fastest point is the cheapest, slowing always costs energy and the whole envelope
is kept: it is the whole signature).
Where that parameter's reach ends (AccSet Acc cannot go below its floor) the envelope would
jump up to another parameter's curve: on the synthetic robot's Tspot.op00, acc's last point
is 2073 J at 3.88 s and v_tcp's next is 2445 J at 4.18 s, a jump no convex (3.1) follows
(R² 0.87 with it). The optimiser never chooses a duration past the energy minimum (its
deadline bounds durations from above only), so the cut loses it nothing; the minimum's
parameter's own rise still places the minimum.

Why not "no other parameter's point is cheaper at an equal *or shorter* duration" (a Pareto
front across parameters): every sweep starts at the programmed setting, and on an operation
whose energy rises as it slows down each parameter's second point is beaten by another
parameter's first, and so on, until the envelope is that one point, which no 4-parameter
curve (3.1) can be fitted on (9 of R4's 16 operations on the synthetic robot). A shorter
point does not help the optimiser reach d: the station model gives an operation exactly d.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from sigfit.errors import SweepError
from sigfit.operation import PARAMETERS
from sigfit.sweep import FLAT_FRACTION, Sweep

#: The "parameter" of an envelope signature (its key in a library).
ENVELOPE = "envelope"


def envelope_mask(
    parameters: Sequence[str], durations_s: np.ndarray, energies_j: np.ndarray
) -> np.ndarray:
    """Which points lie on the lower envelope: no other parameter is cheaper at their duration.

    Point i of parameter p is dropped when another parameter q, whose sweep reaches d_i,
    has E_q(d_i) < E_i, E_q interpolated linearly between q's points. Exact duplicates (the
    programmed setting, where every sweep starts) keep the first.

    Args:
        parameters: the parameter of each point. Shape (n,).
        durations_s, energies_j: each point's duration [s] and energy [J]. Shape (n,).

    Returns:
        bool mask, shape (n,).
    """
    p = np.asarray(parameters)
    d = np.asarray(durations_s, dtype=float)
    e = np.asarray(energies_j, dtype=float)
    keep = np.ones(d.size, dtype=bool)
    for q in dict.fromkeys(p.tolist()):
        mine = p == q
        order = np.argsort(d[mine], kind="stable")
        d_q, e_q = d[mine][order], e[mine][order]
        reach = ~mine & (d >= d_q[0]) & (d <= d_q[-1])
        keep &= ~(reach & (np.interp(d, d_q, e_q) < e))
    same = (d[None, :] == d[:, None]) & (e[None, :] == e[:, None])
    earlier = np.tril(np.ones(same.shape, dtype=bool), k=-1)
    return keep & ~(same & earlier).any(axis=1)


@dataclass(frozen=True)
class Envelope:
    """The lower envelope over parameters of one operation's sweeps (module docstring).

    It reads like a :class:`sigfit.sweep.Sweep` whose points carry their own parameter
    (``durations_s``/``energies_j`` per data set, ``planned_durations_s``,
    ``parameter_values``), ordered by duration in the ``dataset`` the envelope was taken on.

    Attributes:
        operation_id: the operation.
        dataset: the data set whose (d, E) decide the envelope.
        sweeps: the sweeps it is taken over, one per parameter (status ``ok``, with
            ``dataset``).
    """

    operation_id: str
    dataset: str
    sweeps: tuple[Sweep, ...]
    parameter: str = field(default=ENVELOPE, init=False)

    def __post_init__(self) -> None:
        # Canonical order (PARAMETERS): the envelope, its duplicates' owner and its file form
        # do not depend on the order the sweeps were run in.
        rank = {p: k for k, p in enumerate(PARAMETERS)}
        object.__setattr__(
            self, "sweeps", tuple(sorted(self.sweeps, key=lambda s: rank.get(s.parameter, 99)))
        )
        names = [s.parameter for s in self.sweeps]
        if not self.sweeps or len(set(names)) != len(names):
            raise SweepError(
                f"envelope of {self.operation_id}: sweeps of parameters {names}; needs one "
                "or more, each parameter once"
            )
        for s in self.sweeps:
            if s.operation_id != self.operation_id or s.status != "ok":
                raise SweepError(
                    f"envelope of {self.operation_id}: sweep {s.operation_id}/{s.parameter} "
                    f"(status {s.status}) is not an ok sweep of this operation"
                )
            if self.dataset not in s.energies_j:
                raise SweepError(
                    f"envelope of {self.operation_id}: sweep of {s.parameter} has no data set "
                    f"{self.dataset!r} ({', '.join(s.datasets)})"
                )
        params = np.concatenate([[s.parameter] * s.n_points for s in self.sweeps])
        d = np.concatenate([s.durations_s[self.dataset] for s in self.sweeps])
        e = np.concatenate([s.energies_j[self.dataset] for s in self.sweeps])
        keep = np.flatnonzero(envelope_mask(params, d, e))
        order = keep[np.argsort(d[keep], kind="stable")]
        # Past the envelope's energy minimum only the minimum's own parameter stays, all of its
        # points (see the module docstring: the optimiser never goes there, and a switch would
        # be a jump). A minimum within FLAT_FRACTION of the fastest duration is the fastest
        # point: the planner's durations are not strictly monotone in the speed data (a v_tcp
        # cap of 1.25 m/s gave 3.808 s where v2500 gave 3.821 s, Station A R1.op03), and
        # such a point must not cut the rest of the envelope away.
        k_min = int(np.argmin(e[order]))
        at_min = order[k_min]
        if d[at_min] > d[order[0]] * (1.0 + FLAT_FRACTION):
            tail = np.flatnonzero((params == params[at_min]) & (d > d[at_min]))
            tail = tail[np.argsort(d[tail], kind="stable")]
            order = np.concatenate([order[: k_min + 1], tail])
        object.__setattr__(self, "_order", order)
        object.__setattr__(self, "_params", params)

    def _stacked(self, arrays: Sequence[np.ndarray]) -> np.ndarray:
        out = np.concatenate([np.asarray(a, dtype=float) for a in arrays])[self._order]
        out.setflags(write=False)
        return out

    @property
    def n_points(self) -> int:
        return int(self._order.size)

    @property
    def datasets(self) -> tuple[str, ...]:
        return tuple(sorted(set.intersection(*(set(s.datasets) for s in self.sweeps))))

    @property
    def swept_parameters(self) -> tuple[str, ...]:
        return tuple(s.parameter for s in self.sweeps)

    @property
    def parameters(self) -> tuple[str, ...]:
        """The parameter that achieved each envelope point."""
        return tuple(str(p) for p in self._params[self._order])

    @property
    def parameter_values(self) -> np.ndarray:
        """Each point's setting [its parameter's unit]."""
        return self._stacked([s.parameter_values for s in self.sweeps])

    @property
    def planned_durations_s(self) -> np.ndarray:
        return self._stacked([s.planned_durations_s for s in self.sweeps])

    @property
    def durations_s(self) -> dict[str, np.ndarray]:
        return {k: self._stacked([s.durations_s[k] for s in self.sweeps]) for k in self.datasets}

    @property
    def energies_j(self) -> dict[str, np.ndarray]:
        return {k: self._stacked([s.energies_j[k] for s in self.sweeps]) for k in self.datasets}

    @property
    def peak_powers_w(self) -> dict[str, np.ndarray]:
        """Each point's peak power [W], per data set that every sweep recorded it for."""
        return self._recorded("peak_powers_w")

    @property
    def standstill_powers_w(self) -> dict[str, np.ndarray]:
        """Each point's standstill power [W], as :attr:`peak_powers_w`."""
        return self._recorded("standstill_powers_w")

    def _recorded(self, name: str) -> dict[str, np.ndarray]:
        names = [k for k in self.datasets if all(k in getattr(s, name) for s in self.sweeps)]
        return {k: self._stacked([getattr(s, name)[k] for s in self.sweeps]) for k in names}

    def sweep(self, parameter: str) -> Sweep:
        """The sweep of ``parameter``.

        Raises:
            SweepError: not swept.
        """
        for s in self.sweeps:
            if s.parameter == parameter:
                return s
        raise SweepError(
            f"envelope of {self.operation_id}: no sweep of {parameter!r}; it has "
            f"{', '.join(self.swept_parameters)}"
        )

    def to_dict(self) -> dict:
        """JSON-able form: the sweeps and, for other tools, the envelope's point table."""
        return {
            "operation_id": self.operation_id,
            "parameter": ENVELOPE,
            "dataset": self.dataset,
            "sweeps": [s.to_dict() for s in self.sweeps],
            "points": {
                "parameter": list(self.parameters),
                "parameter_value": [float(v) for v in self.parameter_values],
                "planned_duration_s": [float(v) for v in self.planned_durations_s],
                "duration_s": {k: [float(v) for v in a] for k, a in self.durations_s.items()},
                "energy_j": {k: [float(v) for v in a] for k, a in self.energies_j.items()},
                "peak_power_w": {k: [float(v) for v in a] for k, a in self.peak_powers_w.items()},
            },
        }

    @classmethod
    def from_dict(cls, data: dict) -> Envelope:
        """Rebuild from :meth:`to_dict` (the point table is recomputed from the sweeps)."""
        return cls(
            data["operation_id"], data["dataset"], tuple(Sweep.from_dict(s) for s in data["sweeps"])
        )


def sweep_from_dict(data: dict) -> Sweep | Envelope:
    """A :class:`Sweep` or an :class:`Envelope` from its ``to_dict`` form."""
    if data.get("parameter") == ENVELOPE:
        return Envelope.from_dict(data)
    return Sweep.from_dict(data)
