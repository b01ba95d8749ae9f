"""A robot station: operations, robots, shared zones, precedences, deadline (thesis §2.3).

Each robot runs its operations in list order. A zone is held over a *block*: the consecutive
operations of one robot that name it, from the start of the first to the completion of the
last (AllocateZone … ReleaseZone). Two blocks of one zone never overlap (2.3); choosing which
block goes first, for every pair, turns the disjunctive graph into a DAG. The optimisers work
on expected durations D_i = d_i + E[E_i] (mean approximation, §3.3).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from sigfit.peak import PeakPower
from stations.errors import StationsError
from stations.model.energy import Signature, as_signature
from stations.model.graph import CycleFound, reachability, successor_lists, topological_order
from stations.model.power_mode import PowerMode
from stations.model.stochastic import (
    DiscreteDuration,
    Distribution,
    EmpiricalDuration,
    NormalDuration,
    UniformDuration,
)
from stations.model.time_lag import TimeLag

OPERATION_KINDS = ("move", "process", "wait")


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise StationsError(f"{name}: {value!r} is not a number")
    if not math.isfinite(value):
        raise StationsError(f"{name}: {value!r} is not finite")
    return float(value)


def _name(name: str, value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise StationsError(f"{name}: {value!r} is not a non-empty string")
    return value


@dataclass(frozen=True)
class Operation:
    """One move or process step of one robot.

    Attributes:
        id: unique name in the station.
        robot: the robot that executes it.
        kind: ``"move"`` (uses energy, may have a signature), ``"process"`` (weld,
            gripping…) or ``"wait"`` (the robot stands still; cyclic stations only: its
            energy is the power of the power-saving mode it uses times its duration).
        d_min_s: shortest duration d̲_i [s], ≥ 0.
        d_max_s: longest duration [s] (None: no bound beyond the signature's and the deadline;
            for a wait, the cycle time).
        signature: energy g_i(d) (exp2, polynomial or piecewise, :mod:`stations.model.energy`);
            None: the duration is fixed at d_min_s (unless the operation has a static energy)
            and its energy is not counted.
        zones: shared zones held during the operation.
        stochastic: the stochastic part E_i, or None (deterministic).
        mode_powers_w: (mode name, input power [W]) pairs: the operation's power in each
            power-saving mode of its robot where it differs from the mode's own (CTU-IIG's
            location-dependent power). Given, or for a wait, the operation has a *static
            energy* p_mode·d and its duration may range over [d_min_s, d_max_s].
        peak_power: peak DC power p̂_i(d) and standstill power of a move
            (:class:`sigfit.peak.PeakPower`, from the signature's sweep), for a peak cap;
            None: none known.
    """

    id: str
    robot: str
    kind: str
    d_min_s: float
    d_max_s: float | None = None
    signature: Signature | None = None
    zones: tuple[str, ...] = ()
    stochastic: Distribution | None = None
    mode_powers_w: tuple[tuple[str, float], ...] | None = None
    peak_power: PeakPower | None = None

    def __post_init__(self) -> None:
        _name("id", self.id)
        _name("robot", self.robot)
        if self.kind not in OPERATION_KINDS:
            raise StationsError(f"kind: {self.kind!r} is not one of {', '.join(OPERATION_KINDS)}")
        d_min = _number("d_min_s", self.d_min_s)
        if d_min < 0:
            raise StationsError(f"d_min_s: {d_min} s is negative (need d_min_s >= 0)")
        object.__setattr__(self, "d_min_s", d_min)
        if self.d_max_s is not None:
            d_max = _number("d_max_s", self.d_max_s)
            if d_max < d_min:
                raise StationsError(f"d_max_s: {d_max} s is below d_min_s = {d_min} s")
            object.__setattr__(self, "d_max_s", d_max)
        if self.mode_powers_w is not None:
            object.__setattr__(self, "mode_powers_w", _mode_powers(self.mode_powers_w))
        if self.signature is not None:
            if self.kind == "wait":
                raise StationsError("signature: a wait has no signature (its energy is p·d)")
            object.__setattr__(self, "signature", as_signature(self.signature))
        elif self.d_max_s is not None and self.d_max_s != d_min and not self.has_static_energy:
            raise StationsError(
                f"d_max_s: {self.d_max_s} s given without a signature (an operation without "
                f"a signature has the fixed duration d_min_s = {d_min} s)"
            )
        if self.peak_power is not None and not isinstance(self.peak_power, PeakPower):
            raise StationsError(f"peak_power: {self.peak_power!r} is not a PeakPower")
        if isinstance(self.zones, str) or not isinstance(self.zones, Sequence):
            raise StationsError(f"zones: {self.zones!r} is not a list of zone names")
        zones = tuple(_name(f"zones[{k}]", z) for k, z in enumerate(self.zones))
        if len(set(zones)) != len(zones):
            raise StationsError(f"zones: {list(zones)} names a zone twice")
        object.__setattr__(self, "zones", zones)
        if self.stochastic is not None and not isinstance(
            self.stochastic, NormalDuration | UniformDuration | EmpiricalDuration | DiscreteDuration
        ):
            raise StationsError(f"stochastic: {self.stochastic!r} is not a distribution")
        if self.stochastic is not None and self.d_min_s + self.stochastic.mean < 0:
            raise StationsError(
                f"stochastic: mean {self.stochastic.mean} s makes the expected duration "
                f"d_min_s + E[E] = {self.d_min_s + self.stochastic.mean:.6g} s negative"
            )

    @property
    def is_timed(self) -> bool:
        """True when the optimiser chooses d_i (the operation has a signature)."""
        return self.signature is not None

    @property
    def has_static_energy(self) -> bool:
        """True for a wait or an operation with mode powers: energy p_mode·d (cyclic)."""
        return self.kind == "wait" or self.mode_powers_w is not None

    def mode_power_w(self, mode: PowerMode) -> float | None:
        """The operation's power in ``mode`` [W]: its own, else the mode's (None: unusable)."""
        return dict(self.mode_powers_w or ()).get(mode.name, mode.power_w)

    @property
    def upper_duration_s(self) -> float:
        """The largest allowed d_i [s] (inf when only the deadline bounds it)."""
        if self.signature is None and self.has_static_energy:
            if self.d_max_s is not None:
                return self.d_max_s
            return math.inf if self.kind == "wait" else self.d_min_s
        if self.signature is None:
            return self.d_min_s
        bounds = [b for b in (self.d_max_s, self.signature.d_max_s) if b is not None]
        return min(bounds) if bounds else math.inf

    @property
    def mean_extra_s(self) -> float:
        """E[E_i] [s], 0 for a deterministic operation."""
        return 0.0 if self.stochastic is None else self.stochastic.mean

    def energy_j(self, duration_s: float) -> float:
        """g_i(d) [J]; 0 for an operation without a signature."""
        return 0.0 if self.signature is None else float(self.signature.energy_j(duration_s))


@dataclass(frozen=True)
class ZoneBlock:
    """Consecutive operations of one robot that hold one zone.

    Attributes:
        zone: the zone.
        robot: the robot.
        operation_ids: the operations, in execution order; the block is named by the first.
    """

    zone: str
    robot: str
    operation_ids: tuple[str, ...]

    @property
    def key(self) -> str:
        """The block's name in zone orders: its first operation id."""
        return self.operation_ids[0]


@dataclass(frozen=True)
class Station:
    """Operations, resources and the productivity requirement of one station.

    Attributes:
        name: station name.
        deadline_s: t_d [s] in (2.4).
        gamma: γ in (2.4), in (0, 1]; used by the stochastic methods.
        robots: robot names.
        zones: shared zone names.
        operations: all operations; each robot's operations run in this list's order.
        precedences: (before_id, after_id) pairs, S_after ≥ C_before (2.2).
        cycle_time_s: CT [s] of a *cyclic* station (None: one run to a deadline). Each robot
            then repeats its operations every CT with no gap between them (its idle time is
            its waits): S_next = C_prev, S_first + CT = C_last. The loop is cut after the last
            operation (CTU-IIG's ``last_in_cycle``): that fixes which occurrence of each
            operation is cycle 0 for the lags; the robots' phases are free otherwise. The
            deadline equals CT; zone blocks are kept apart modulo CT.
        lags: time lags S_to − S_from ≥ l − CT·h (cyclic stations only).
        power_modes: robot → its power-saving modes (a wait uses one whose minimal idle time
            fits); robots not named have none.
    """

    name: str
    deadline_s: float
    gamma: float
    robots: tuple[str, ...]
    zones: tuple[str, ...]
    operations: tuple[Operation, ...]
    precedences: tuple[tuple[str, str], ...] = ()
    cycle_time_s: float | None = None
    lags: tuple[TimeLag, ...] = ()
    power_modes: Mapping[str, tuple[PowerMode, ...]] = field(default_factory=dict)
    _index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _name("name", self.name)
        deadline = _number("deadline_s", self.deadline_s)
        if deadline <= 0:
            raise StationsError(f"deadline_s: {deadline} s is not positive")
        object.__setattr__(self, "deadline_s", deadline)
        gamma = _number("gamma", self.gamma)
        if not 0 < gamma <= 1:
            raise StationsError(f"gamma: {gamma} is outside (0, 1]")
        object.__setattr__(self, "gamma", gamma)
        for attr in ("robots", "zones"):
            values = tuple(getattr(self, attr))
            for k, v in enumerate(values):
                _name(f"{attr}[{k}]", v)
            dup = sorted({v for v in values if values.count(v) > 1})
            if dup:
                raise StationsError(f"{attr}: {dup[0]!r} is listed twice")
            object.__setattr__(self, attr, values)
        object.__setattr__(self, "operations", tuple(self.operations))
        if not self.operations:
            raise StationsError("operations: empty; a station has at least one operation")
        index: dict[str, int] = {}
        for k, op in enumerate(self.operations):
            if not isinstance(op, Operation):
                raise StationsError(f"operations[{k}]: {op!r} is not an Operation")
            if op.id in index:
                raise StationsError(
                    f"operations[{k}].id: {op.id!r} is already operations[{index[op.id]}]"
                )
            index[op.id] = k
            if op.robot not in self.robots:
                raise StationsError(
                    f"operations[{k}].robot: unknown robot {op.robot!r}; robots are "
                    f"{', '.join(self.robots) or '(none)'}"
                )
            for j, z in enumerate(op.zones):
                if z not in self.zones:
                    raise StationsError(
                        f"operations[{k}].zones[{j}]: unknown zone {z!r}; zones are "
                        f"{', '.join(self.zones) or '(none)'}"
                    )
        object.__setattr__(self, "_index", index)
        precedences = []
        for k, pair in enumerate(self.precedences):
            if isinstance(pair, str) or not isinstance(pair, Sequence) or len(pair) != 2:
                raise StationsError(f"precedences[{k}]: {pair!r} is not [before_id, after_id]")
            for j, op_id in enumerate(pair):
                if op_id not in index:
                    raise StationsError(
                        f"precedences[{k}][{j}]: unknown operation {op_id!r}" + _known(list(index))
                    )
            if pair[0] == pair[1]:
                raise StationsError(
                    f"precedences[{k}]: {list(pair)} makes {pair[0]!r} precede itself"
                )
            precedences.append((str(pair[0]), str(pair[1])))
        object.__setattr__(self, "precedences", tuple(precedences))
        self._check_cycle()
        self.check_energy_range(self.deadline_s)
        try:
            self.base_order  # noqa: B018 - computes and caches; raises on a cycle
        except CycleFound as e:
            names = [self.operations[i].id for i in e.cycle]
            raise StationsError(
                "precedences: cycle "
                + " -> ".join(names + names[:1])
                + " (robot order and precedences must form a DAG)"
            ) from None
        self._check_zone_blocks_orderable()

    # ------------------------------------------------------------------ structure

    @property
    def is_cyclic(self) -> bool:
        return self.cycle_time_s is not None

    def modes_of(self, robot: str) -> tuple[PowerMode, ...]:
        return tuple(self.power_modes.get(robot, ()))

    def _check_cycle(self) -> None:
        modes = {}
        for robot, ms in dict(self.power_modes).items():
            if robot not in self.robots:
                raise StationsError(
                    f"power_modes: unknown robot {robot!r}; robots are {', '.join(self.robots)}"
                )
            ms = tuple(ms)
            for j, m in enumerate(ms):
                if not isinstance(m, PowerMode):
                    raise StationsError(f"power_modes[{robot!r}][{j}]: {m!r} is not a PowerMode")
            names = [m.name for m in ms]
            if len(set(names)) != len(names):
                raise StationsError(f"power_modes[{robot!r}]: mode names {names} repeat")
            modes[robot] = ms
        object.__setattr__(self, "power_modes", modes)
        object.__setattr__(self, "lags", tuple(self.lags))
        if self.cycle_time_s is None:
            if self.lags:
                raise StationsError("lags: given without cycle_time_s (lags need a cycle)")
            for k, op in enumerate(self.operations):
                if op.has_static_energy:
                    raise StationsError(
                        f"operations[{k}] {op.id!r}: a wait or mode powers need a cyclic "
                        "station (cycle_time_s)"
                    )
            return
        ct = _number("cycle_time_s", self.cycle_time_s)
        if ct <= 0:
            raise StationsError(f"cycle_time_s: {ct} s is not positive")
        if abs(self.deadline_s - ct) > 1e-12 * ct:
            raise StationsError(
                f"deadline_s: {self.deadline_s} s differs from cycle_time_s = {ct} s (a cyclic "
                "station's deadline is its cycle time)"
            )
        object.__setattr__(self, "cycle_time_s", ct)
        for k, lag in enumerate(self.lags):
            if not isinstance(lag, TimeLag):
                raise StationsError(f"lags[{k}]: {lag!r} is not a TimeLag")
            for name in (lag.from_id, lag.to_id):
                if name not in self._index:
                    raise StationsError(
                        f"lags[{k}]: unknown operation {name!r}" + _known(list(self._index))
                    )
        for k, op in enumerate(self.operations):
            for mode_name, _ in op.mode_powers_w or ():
                if mode_name not in [m.name for m in self.modes_of(op.robot)]:
                    raise StationsError(
                        f"operations[{k}] {op.id!r}: mode_powers_w names mode {mode_name!r}, "
                        f"not a mode of robot {op.robot!r}"
                    )
            if op.has_static_energy and not any(
                op.mode_power_w(m) is not None for m in self.modes_of(op.robot)
            ):
                raise StationsError(
                    f"operations[{k}] {op.id!r}: robot {op.robot!r} has no power-saving mode "
                    "with a power for it (a wait needs at least one)"
                )

    def check_energy_range(self, deadline_s: float) -> None:
        """Refuse a signature that overflows where the optimisers may place d_i.

        g is convex, so g and g' are largest in size at an end of [d̲_i, min(d̄_i, t_d)]; both
        must be finite floats there (ψ2 = 800 1/s makes e^(ψ2·d) inf already at d = 1 s, and
        CasADi then fails inside its solver instead of saying which operation it was).

        Raises:
            StationsError: ``operations[k] 'id': signature overflows ...`` with the duration,
                the value and ψ.
        """
        for k, op in enumerate(self.operations):
            if op.signature is None:
                continue
            for d in (op.d_min_s, min(op.upper_duration_s, float(deadline_s))):
                with np.errstate(over="ignore", invalid="ignore"):
                    values = (float(op.energy_j(d)), float(op.signature.denergy_dd(d)))
                if not all(math.isfinite(v) for v in values):
                    raise StationsError(
                        f"operations[{k}] {op.id!r}: signature overflows at d = {d:g} s "
                        f"(g = {values[0]:g} J, g' = {values[1]:g} J/s, signature "
                        f"{op.signature.to_dict()}); give it a d_max_s where g is finite"
                    )

    def index(self, operation_id: str) -> int:
        """Position of an operation in :attr:`operations`."""
        try:
            return self._index[operation_id]
        except KeyError:
            raise StationsError(
                f"unknown operation {operation_id!r}" + _known(list(self._index))
            ) from None

    @property
    def operation_ids(self) -> tuple[str, ...]:
        return tuple(op.id for op in self.operations)

    @cached_property
    def robot_sequences(self) -> dict[str, tuple[int, ...]]:
        """Operation indices of each robot, in execution order."""
        seqs: dict[str, list[int]] = {r: [] for r in self.robots}
        for k, op in enumerate(self.operations):
            seqs[op.robot].append(k)
        return {r: tuple(v) for r, v in seqs.items()}

    @cached_property
    def base_arcs(self) -> tuple[tuple[int, int], ...]:
        """Arcs (u, v), S_v ≥ C_u, from robot order and explicit precedences (no zones)."""
        arcs = []
        for seq in self.robot_sequences.values():
            arcs.extend(zip(seq[:-1], seq[1:], strict=True))
        arcs.extend((self._index[a], self._index[b]) for a, b in self.precedences)
        return tuple(arcs)

    @cached_property
    def base_order(self) -> tuple[int, ...]:
        return tuple(topological_order(len(self.operations), self.base_arcs))

    @cached_property
    def base_successors(self) -> tuple[tuple[int, ...], ...]:
        return tuple(map(tuple, successor_lists(len(self.operations), self.base_arcs)))

    @cached_property
    def base_reachability(self) -> np.ndarray:
        """R[u, v]: a path of robot order and precedences leads from u to v. Shape (n, n)."""
        return reachability(len(self.operations), self.base_order, self.base_successors)

    @cached_property
    def blocks(self) -> tuple[ZoneBlock, ...]:
        """All zone blocks, zone by zone in :attr:`zones` order, then by robot and time."""
        out = []
        for z in self.zones:
            for r in self.robots:
                current: list[str] = []
                for k in self.robot_sequences[r]:
                    op = self.operations[k]
                    if z in op.zones:
                        current.append(op.id)
                    elif current:
                        out.append(ZoneBlock(z, r, tuple(current)))
                        current = []
                if current:
                    out.append(ZoneBlock(z, r, tuple(current)))
        return tuple(out)

    @cached_property
    def blocks_by_zone(self) -> dict[str, tuple[ZoneBlock, ...]]:
        return {z: tuple(b for b in self.blocks if b.zone == z) for z in self.zones}

    def block(self, zone: str, key: str) -> ZoneBlock:
        """The block of ``zone`` whose first operation is ``key``."""
        for b in self.blocks_by_zone.get(zone, ()):
            if b.key == key:
                return b
        keys = [b.key for b in self.blocks_by_zone.get(zone, ())]
        raise StationsError(
            f"zone {zone!r} has no block starting at {key!r}; its blocks start at "
            f"{', '.join(keys) or '(none)'}"
        )

    def forced_before(self, a: ZoneBlock, b: ZoneBlock) -> bool:
        """True when robot order and precedences alone force block ``a`` before block ``b``.

        If some operation of a precedes some operation of b, then b before a would need
        S_first(a) ≥ C_last(b) ≥ C_b > S_b ≥ C_a ≥ S_first(a): only a before b is possible.
        Since a block's operations are a robot chain, it suffices to test first(a) ⇝ last(b).
        """
        u = self._index[a.operation_ids[0]]
        v = self._index[b.operation_ids[-1]]
        return bool(self.base_reachability[u, v])

    @cached_property
    def free_block_pairs(self) -> tuple[tuple[ZoneBlock, ZoneBlock], ...]:
        """Pairs of blocks of one zone whose order is not forced: one binary each."""
        pairs = []
        for z in self.zones:
            bs = self.blocks_by_zone[z]
            for i in range(len(bs)):
                for j in range(i + 1, len(bs)):
                    if not (self.forced_before(bs[i], bs[j]) or self.forced_before(bs[j], bs[i])):
                        pairs.append((bs[i], bs[j]))
        return tuple(pairs)

    @cached_property
    def forced_block_arcs(self) -> tuple[tuple[int, int], ...]:
        """Arcs last(a) → first(b) for pairs whose order the DAG already forces."""
        arcs = []
        for z in self.zones:
            bs = self.blocks_by_zone[z]
            for a in bs:
                for b in bs:
                    if a is not b and self.forced_before(a, b):
                        arcs.append(
                            (self._index[a.operation_ids[-1]], self._index[b.operation_ids[0]])
                        )
        return tuple(arcs)

    def _check_zone_blocks_orderable(self) -> None:
        for z in self.zones:
            bs = self.blocks_by_zone[z]
            for i in range(len(bs)):
                for j in range(i + 1, len(bs)):
                    if self.forced_before(bs[i], bs[j]) and self.forced_before(bs[j], bs[i]):
                        raise StationsError(
                            f"zones: blocks of zone {z!r} starting at {bs[i].key!r} and "
                            f"{bs[j].key!r} must each precede the other (precedences cross "
                            "inside the zone); no zone order is feasible"
                        )

    def zone_arcs(self, zone_orders: Mapping[str, Sequence[str]]) -> tuple[tuple[int, int], ...]:
        """Arcs last(b_k) → first(b_k+1) for consecutive blocks in every zone order.

        Args:
            zone_orders: for each zone with more than one block, the keys (first operation
                ids) of all its blocks in the order they hold the zone.

        Raises:
            StationsError: unknown zone or block, or a zone order that misses or repeats one.
        """
        arcs = []
        for z, keys in zone_orders.items():
            if z not in self.blocks_by_zone:
                raise StationsError(
                    f"zone_orders: unknown zone {z!r}; zones are {', '.join(self.zones)}"
                )
            expected = sorted(b.key for b in self.blocks_by_zone[z])
            if sorted(keys) != expected:
                raise StationsError(
                    f"zone_orders[{z!r}]: {list(keys)} is not an order of its blocks {expected}"
                )
            blocks = [self.block(z, k) for k in keys]
            for a, b in zip(blocks[:-1], blocks[1:], strict=True):
                arcs.append((self._index[a.operation_ids[-1]], self._index[b.operation_ids[0]]))
        missing = [
            z for z in self.zones if len(self.blocks_by_zone[z]) > 1 and z not in zone_orders
        ]
        if missing:
            raise StationsError(
                f"zone_orders: no order for zone {missing[0]!r} (blocks "
                f"{[b.key for b in self.blocks_by_zone[missing[0]]]})"
            )
        return tuple(arcs)

    def arcs(
        self,
        zone_orders: Mapping[str, Sequence[str]] | None = None,
        extra: Sequence[tuple[int, int]] = (),
    ) -> tuple[tuple[int, int], ...]:
        """Arcs (u, v), S_v ≥ C_u, of the station's DAG, in this order: robot order and
        precedences (:attr:`base_arcs`), the block orders those force
        (:attr:`forced_block_arcs`), consecutive blocks of ``zone_orders``
        (:meth:`zone_arcs`, none when None), then ``extra``.

        With complete zone orders the forced arcs are implied by the others (a block is a
        robot chain), so they change no longest path; they matter when zone orders are left
        open.

        Raises:
            StationsError: as :meth:`zone_arcs`.
        """
        zone = self.zone_arcs(zone_orders) if zone_orders is not None else ()
        return self.base_arcs + self.forced_block_arcs + zone + tuple(extra)

    # ------------------------------------------------------------------ durations
    def expected_durations_s(self, durations_s: Mapping[str, float] | None = None) -> np.ndarray:
        """E[D_i] = d_i + E[E_i] [s] (mean approximation). Shape (n,).

        Args:
            durations_s: d_i for some or all operations; missing ones take d_min_s.
        """
        d = self.deterministic_durations_s(durations_s)
        return d + np.array([op.mean_extra_s for op in self.operations])

    def deterministic_durations_s(
        self, durations_s: Mapping[str, float] | None = None
    ) -> np.ndarray:
        """d_i [s], d_min_s where not given. Shape (n,)."""
        d = np.array([op.d_min_s for op in self.operations])
        for op_id, value in (durations_s or {}).items():
            d[self.index(op_id)] = float(value)
        return d

    def energy_j(self, durations_s: Mapping[str, float]) -> float:
        """Σ g_i(d_i) over operations with a signature [J] (objective of §3.3)."""
        d = self.deterministic_durations_s(durations_s)
        return float(sum(op.energy_j(d[k]) for k, op in enumerate(self.operations)))

    def with_deadline(self, deadline_s: float) -> Station:
        """A copy with another deadline (of a cyclic station: another cycle time)."""
        if self.is_cyclic:
            return dataclasses.replace(self, deadline_s=deadline_s, cycle_time_s=deadline_s)
        return dataclasses.replace(self, deadline_s=deadline_s)

    def with_signatures(self, signatures: Mapping[str, Any]) -> Station:
        """A copy in which operations take signatures (e.g. from a sigfit library) by id, and
        with a fitted sigfit signature its peak power p̂(d) (None when its sweep has none)."""
        ops = list(self.operations)
        for op_id, sig in signatures.items():
            k = self.index(op_id)
            peak = getattr(sig, "peak_power", ops[k].peak_power)
            ops[k] = dataclasses.replace(ops[k], signature=as_signature(sig), peak_power=peak)
        return dataclasses.replace(self, operations=tuple(ops))


def _mode_powers(raw: Any) -> tuple[tuple[str, float], ...]:
    """Validated (mode name, power [W]) pairs of :attr:`Operation.mode_powers_w`."""
    if isinstance(raw, Mapping):
        raw = list(raw.items())
    if isinstance(raw, str) or not isinstance(raw, Sequence):
        raise StationsError(f"mode_powers_w: {raw!r} is not a mapping mode -> power [W]")
    out = []
    for k, pair in enumerate(raw):
        if isinstance(pair, str) or not isinstance(pair, Sequence) or len(pair) != 2:
            raise StationsError(f"mode_powers_w[{k}]: {pair!r} is not (mode, power_w)")
        name = _name(f"mode_powers_w[{k}]", pair[0])
        power = _number(f"mode_powers_w[{name!r}]", pair[1])
        if power < 0:
            raise StationsError(f"mode_powers_w[{name!r}]: {power} W is negative")
        out.append((name, power))
    names = [n for n, _ in out]
    if len(set(names)) != len(names):
        raise StationsError(f"mode_powers_w: modes {names} repeat")
    return tuple(out)


def _known(names: list[str]) -> str:
    shown = ", ".join(names[:12]) + (", …" if len(names) > 12 else "")
    return f"; operations are {shown}" if names else "; the station has no operations"
