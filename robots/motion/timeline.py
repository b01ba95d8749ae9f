"""A timeline: the planned pieces in order, with the instruction that owns each stretch."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robots.motion.move_limits import MoveLimits
from robots.motion.pieces import Piece


@dataclass(frozen=True)
class TimelineEntry:
    index: int
    line: int
    name: str
    tool: np.ndarray | None
    limits: MoveLimits | None = None  # of the motion this entry owns; None: no motion
    source: object = None  # the instruction's SourceRef (path:line:column), for messages

    @classmethod
    def of(cls, index: int, ins, name: str, tool, limits: MoveLimits | None = None):
        """The entry of program instruction ``ins`` (its line and source) at ``index``."""
        return cls(index, ins.source.line, name, tool, limits, ins.source)


@dataclass
class Timeline:
    """Pieces placed in time; each piece's samples belong to entries by local time."""

    pieces: list = field(default_factory=list)  # (t0, piece, [(t_local, entry_pos)])
    entry_starts: list = field(default_factory=list)
    entries: list = field(default_factory=list)
    t: float = 0.0

    def start_entry(self, entry: TimelineEntry, at: float) -> int:
        self.entries.append(entry)
        self.entry_starts.append(at)
        return len(self.entries) - 1

    def add(self, piece: Piece, owners: list[tuple[float, int]]) -> None:
        if piece.duration_s > 0.0:
            self.pieces.append((self.t, piece, owners))
        self.t += piece.duration_s
