"""A bounded memo of a pure function's results in this process (no dependencies: every layer
of robots, and sigfit, use it)."""

from __future__ import annotations


class Memo:
    """Results of a pure function in this process, by a key that determines them, so a hit
    returns the value a new computation would. Bounded: the oldest half goes when it is full.
    A result of None is not kept (it is computed again)."""

    def __init__(self, max_entries: int) -> None:
        self.max_entries = max_entries
        self.entries: dict = {}

    def get(self, key, compute):
        value = self.entries.get(key)
        if value is None:
            if len(self.entries) >= self.max_entries:
                for old in list(self.entries)[: self.max_entries // 2]:
                    del self.entries[old]
            value = self.entries[key] = compute()
        return value
