"""Minimum makespan with every operation at its fastest: exact branch and bound over zone orders.

With d_i = d̲_i the only decisions are the zone orders, and the problem is a job shop
generalised to blocks: each zone is a machine, each block a job-shop operation of length
P_b = Σ D_i over its operations, and robot order plus precedences are the job routes
(thesis §3.3, "Operation Scheduling": the makespan + normal method needs this order).

The search branches on pairs of blocks of one zone (which goes first) and is exact:

* heads r_i (earliest start) and tails q_i (longest path after C_i) of the partial DAG are
  kept up to date incrementally as arcs are added; an arc that closes a cycle ends the node;
* lower bound: max(critical path max_i r_i + D_i + q_i, Jackson's preemptive one-machine
  bound of every zone with its blocks' heads, lengths and tails);
* immediate selection: if putting block a before b forces
  r_last(a) + D_last(a) + D_first(b) + q_first(b) ≥ UB, b must precede a, so the arc is fixed
  without branching (no optimum better than UB is lost);
* a node whose earliest-start schedule has no zone overlap is solved: its critical path is
  both a bound and the makespan of a feasible schedule.

The search is depth first, the child with the smaller pair bound first, on the conflicting
pair whose weaker order is most costly. It proves optimality when the tree is exhausted.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

import numpy as np

from stations.errors import StationsError
from stations.model.graph import earliest_starts, predecessor_lists, tails, topological_order
from stations.model.schedule import zone_orders_from_starts
from stations.model.station import Station
from stations.optimize.result import OptimizationResult

#: Default wall-time limit of the search [s] (ft06, la01–la05: ≤ 4 s; ft10 stops at it).
TIME_LIMIT_S = 60.0


@dataclass(frozen=True)
class MakespanProblem:
    """The disjunctive graph of a station at fastest durations (stage 1 of the method).

    Attributes:
        station: the station.
        durations_s: D_i = d̲_i + E[E_i] [s]. Shape (n,).
        arcs: fixed arcs (robot order, precedences, zone orders forced by them).
        blocks: (first op, last op, length P_b [s], zone name) per block.
        pairs: free block pairs (index into ``blocks``), one binary decision each.
    """

    station: Station
    durations_s: np.ndarray
    arcs: tuple[tuple[int, int], ...]
    blocks: tuple[tuple[int, int, float, str], ...]
    pairs: tuple[tuple[int, int], ...]

    @property
    def n_operations(self) -> int:
        return len(self.durations_s)


def build_makespan(station: Station) -> MakespanProblem:
    """Stage 1: durations, fixed arcs, blocks and free pairs of the station."""
    dur = station.expected_durations_s()
    block_index = {}
    blocks = []
    for b in station.blocks:
        ks = [station.index(i) for i in b.operation_ids]
        block_index[(b.zone, b.key)] = len(blocks)
        blocks.append((ks[0], ks[-1], float(sum(dur[k] for k in ks)), b.zone))
    pairs = tuple(
        (block_index[(a.zone, a.key)], block_index[(b.zone, b.key)])
        for a, b in station.free_block_pairs
    )
    return MakespanProblem(
        station=station,
        durations_s=dur,
        arcs=station.arcs(),
        blocks=tuple(blocks),
        pairs=pairs,
    )


class _Search:
    """Depth-first branch and bound; mutable state lives here, never at module level."""

    def __init__(self, problem: MakespanProblem, time_limit_s: float, node_limit: int) -> None:
        self.pb = problem
        n = problem.n_operations
        self.p = [float(x) for x in problem.durations_s]
        self.succ: list[list[int]] = [[] for _ in range(n)]
        self.pred: list[list[int]] = [[] for _ in range(n)]
        for u, v in problem.arcs:
            self.succ[u].append(v)
            self.pred[v].append(u)
        order = topological_order(n, problem.arcs)
        d = np.asarray(self.p)
        self.r = [float(x) for x in earliest_starts(order, predecessor_lists(n, problem.arcs), d)]
        self.q = [float(x) for x in tails(order, self.succ, d)]
        self.blocks = problem.blocks
        self.pairs = problem.pairs
        self.state = [0] * len(self.pairs)  # +1: a before b, −1: b before a, 0: open
        zones: dict[str, list[int]] = {}
        for k, blk in enumerate(self.blocks):
            zones.setdefault(blk[3], []).append(k)
        self.zone_blocks = [v for v in zones.values() if len(v) > 1]
        self.tol = 1e-9 * max(1.0, sum(self.p))
        # With integer durations every makespan and every bound here is an integer, so a
        # node can be pruned as soon as its bound exceeds UB − 1 (prune margin 1/2).
        self.integral = all(abs(x - round(x)) <= 1e-12 * max(1.0, abs(x)) for x in self.p)
        self.margin = 0.5 if self.integral else self.tol
        self.first_only = False
        self.ub = math.inf
        self.best_starts: list[float] | None = None
        self.nodes = 0
        self.deadline = time.perf_counter() + time_limit_s
        self.node_limit = node_limit
        self.stopped = False
        self.root_bound = -math.inf

    # ---------------------------------------------------------------- graph updates
    def add_arc(self, u: int, v: int, added: list[tuple[int, int]]) -> bool:
        """Add S_v ≥ C_u and propagate heads and tails; False when a cycle appears."""
        self.succ[u].append(v)
        self.pred[v].append(u)
        added.append((u, v))
        # Heads r grow forward along successors, tails q backward along predecessors: the
        # same rule, values[x] ≥ values[w] + p[w], run once each way.
        return self._lift(self.r, self.succ, u, v) and self._lift(self.q, self.pred, v, u)

    def _lift(self, values: list[float], adjacent: list[list[int]], src: int, dst: int) -> bool:
        """Raise values[dst] to values[src] + p[src] and push the rise along ``adjacent``.

        False when the rise comes back to ``dst`` (dst ⇝ src ⇝ dst: a cycle).
        """
        p, tol = self.p, self.tol
        if values[src] + p[src] > values[dst] + tol:
            values[dst] = values[src] + p[src]
            stack = [dst]
            while stack:
                w = stack.pop()
                cw = values[w] + p[w]
                for x in adjacent[w]:
                    if cw > values[x] + tol:
                        if x == dst:
                            return False
                        values[x] = cw
                        stack.append(x)
        return True

    def undo(self, added: list[tuple[int, int]]) -> None:
        for u, v in reversed(added):
            self.succ[u].pop()
            self.pred[v].pop()
        added.clear()

    def fix(self, k: int, a_first: bool, added: list[tuple[int, int]]) -> bool:
        a, b = self.pairs[k]
        if not a_first:
            a, b = b, a
        self.state[k] = 1 if a_first else -1
        return self.add_arc(self.blocks[a][1], self.blocks[b][0], added)

    # ---------------------------------------------------------------- bounds
    def pair_bounds(self, k: int) -> tuple[float, float]:
        """Makespan bounds if a goes first, and if b goes first."""
        a, b = self.pairs[k]
        fa, la = self.blocks[a][0], self.blocks[a][1]
        fb, lb = self.blocks[b][0], self.blocks[b][1]
        r, q, p = self.r, self.q, self.p
        return (r[la] + p[la] + p[fb] + q[fb], r[lb] + p[lb] + p[fa] + q[fa])

    def lower_bound(self) -> float:
        r, p, q = self.r, self.p, self.q
        lb = max(r[i] + p[i] + q[i] for i in range(len(p)))
        for ks in self.zone_blocks:
            jobs = [(r[self.blocks[k][0]], self.blocks[k][2], q[self.blocks[k][1]]) for k in ks]
            lb = max(lb, _jackson_preemptive(jobs))
        return lb

    # ---------------------------------------------------------------- search
    def run(self) -> None:
        """Dive for a first schedule, then search with targets rising from the lower bound.

        A complete search with an artificial upper bound t either finds a schedule below t
        (and then, being a complete branch and bound from there on, proves the optimum) or
        proves that none exists below t, which raises the lower bound to t. Low targets make
        immediate selection fix most pairs, so the proof near the optimum is cheap; a plain
        depth-first search would first wander through poor schedules.
        """
        lower = self.root_bound = self.lower_bound()
        self.proven_lower = lower
        self.first_only = True
        self.explore()
        self.first_only = False
        self.stopped = False  # the dive stops itself at its first schedule
        if self.best_starts is None:  # the dive exhausted the tree: no schedule at all
            return
        upper = self.ub
        # Integral data: makespans are integers, so "none below t" means "optimum ≥ t".
        done = 0.5 if self.integral else 2 * self.tol
        while upper - lower > done:
            if self.integral:
                target = max(lower + 1, math.ceil(lower + 0.1 * (upper - lower)))
            else:
                target = lower + max(0.1 * (upper - lower), 4 * self.tol)
            target = min(target, upper)
            self.ub = target
            self.explore()
            if self.ub < target - self.tol:  # a schedule below the target
                upper = self.ub
                if not self.stopped:  # ...and the search from there on was complete
                    lower = upper
                break
            self.ub = upper
            if self.stopped:
                break
            lower = target if self.integral else target - self.tol
            if target >= upper:
                lower = upper
        self.ub = upper
        self.proven_lower = lower

    def explore(self) -> None:
        self.nodes += 1
        # Limits apply once a schedule exists: the first dive is at most one node per pair.
        if self.best_starts is not None and (
            self.nodes >= self.node_limit
            or (self.nodes % 256 == 0 and time.perf_counter() > self.deadline)
        ):
            self.stopped = True
        if self.stopped:
            return
        saved_r, saved_q, saved_state = self.r[:], self.q[:], self.state[:]
        added: list[tuple[int, int]] = []
        try:
            self._explore(added)
        finally:
            self.undo(added)
            self.r, self.q, self.state = saved_r, saved_q, saved_state

    def _explore(self, added: list[tuple[int, int]]) -> None:
        target = self.ub - self.margin
        # Immediate selection until nothing changes.
        changed = True
        while changed:
            changed = False
            for k in range(len(self.pairs)):
                if self.state[k]:
                    continue
                lab, lba = self.pair_bounds(k)
                if lab >= target and lba >= target:
                    return
                if lab >= target or lba >= target:
                    if not self.fix(k, a_first=lba >= target, added=added):
                        return
                    changed = True
        if self.lower_bound() >= target:
            return
        r, p = self.r, self.p
        best_k, best_score, best_bounds = -1, -math.inf, (0.0, 0.0)
        for k in range(len(self.pairs)):
            if self.state[k]:
                continue
            a, b = self.pairs[k]
            sa, ca = r[self.blocks[a][0]], r[self.blocks[a][1]] + p[self.blocks[a][1]]
            sb, cb = r[self.blocks[b][0]], r[self.blocks[b][1]] + p[self.blocks[b][1]]
            if min(ca, cb) - max(sa, sb) > self.tol:
                bounds = self.pair_bounds(k)
                score = min(bounds)
                if score > best_score:
                    best_k, best_score, best_bounds = k, score, bounds
        if best_k < 0:
            # No overlap left: the earliest-start schedule is feasible and meets the bound.
            makespan = max(r[i] + p[i] for i in range(len(p)))
            if makespan < self.ub - self.tol:
                self.ub = makespan
                self.best_starts = r[:]
                if self.first_only:
                    self.stopped = True
            return
        for a_first in sorted((True, False), key=lambda f: best_bounds[0 if f else 1]):
            child: list[tuple[int, int]] = []
            saved_r, saved_q, saved_state = self.r[:], self.q[:], self.state[:]
            if self.fix(best_k, a_first, child):
                self.explore()
            self.undo(child)
            self.r, self.q, self.state = saved_r, saved_q, saved_state
            if self.stopped:
                return


def _jackson_preemptive(jobs: list[tuple[float, float, float]]) -> float:
    """Preemptive one-machine bound: max_j C_j + q_j of Jackson's largest-tail-first rule.

    Args:
        jobs: (release r_j, length p_j, tail q_j) per job [s].
    """
    jobs = sorted(jobs)
    heap: list[tuple[float, float]] = []
    t, i, lb, n = jobs[0][0], 0, 0.0, len(jobs)
    while i < n or heap:
        if not heap:
            t = max(t, jobs[i][0])
        while i < n and jobs[i][0] <= t:
            heapq.heappush(heap, (-jobs[i][2], jobs[i][1]))
            i += 1
        neg_q, remaining = heapq.heappop(heap)
        next_release = jobs[i][0] if i < n else math.inf
        run = min(remaining, next_release - t)
        t += run
        remaining -= run
        if remaining <= 1e-12:
            lb = max(lb, t - neg_q)
        else:
            heapq.heappush(heap, (neg_q, remaining))
    return lb


def solve_makespan(
    station: Station, *, time_limit_s: float | None = None, node_limit: int = 5_000_000
) -> OptimizationResult:
    """Minimum makespan with d_i = d̲_i: exact branch and bound over zone-block orders.

    Args:
        station: the station (its deadline is not imposed; it is only compared).
        time_limit_s: wall-time limit [s] (None: :data:`TIME_LIMIT_S`); when hit the status is
            ``limit``.
        node_limit: limit on search nodes.

    Returns:
        objective = makespan [s], bound = proven lower bound [s], the earliest-start schedule
        of the best order, its zone orders.
    """
    t0 = time.perf_counter()
    time_limit_s = TIME_LIMIT_S if time_limit_s is None else float(time_limit_s)
    problem = build_makespan(station)
    search = _Search(problem, time_limit_s, node_limit)
    search.run()
    elapsed = time.perf_counter() - t0
    ids = station.operation_ids
    if search.best_starts is None:
        if search.stopped:
            raise StationsError(
                f"makespan: no schedule found within {time_limit_s} s / {node_limit} nodes"
            )
        raise StationsError("makespan: no feasible zone order exists")  # excluded by Station
    starts = dict(zip(ids, search.best_starts, strict=True))
    durations = {op.id: op.d_min_s for op in station.operations}
    proven = not search.stopped
    bound = search.ub if proven else min(search.ub, max(search.proven_lower, 0.0))
    status = "optimal" if proven else "limit"
    msg = (
        f"minimum makespan {search.ub:.6g} s proven in {search.nodes} nodes"
        if proven
        else f"best makespan {search.ub:.6g} s, bound {bound:.6g} s after {search.nodes} nodes "
        "(limit reached)"
    )
    if search.ub > station.deadline_s + 1e-9:
        msg += f"; exceeds the deadline {station.deadline_s:.6g} s"
    return OptimizationResult(
        method="makespan",
        status=status,
        message=msg,
        objective=search.ub,
        objective_unit="s",
        bound=bound,
        durations_s=durations,
        starts_s=starts,
        zone_orders=zone_orders_from_starts(station, starts),
        solve_time_s=elapsed,
        station=station,
        deadline_s=None,
        details={
            "nodes": search.nodes,
            "root_bound_s": search.root_bound,
            "pairs": len(problem.pairs),
        },
        bound_source="branch and bound: exhausted search"
        if proven
        else "branch and bound: smallest one-machine bound of the open nodes",
    )
