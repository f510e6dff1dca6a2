"""Hold the newest messages of a run back until they can no longer be after the run's end.

The robot supervisor ends a run at the stamp of the state it judged; a lockstep simulator may
have published up to one grant window past it. The recorder keeps `tail_ns` of sim time
unwritten, so when the stop names the end, later states never reach the recording or the bag
and both are the same on every machine (docs/recorder.md).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Generic, TypeVar

Item = TypeVar('Item')
# Sim time kept back: twice the default grant window of 1 s (foothold_supervisor.clearance).
RUN_END_TAIL_S = 2.0


class RunTail(Generic[Item]):
    """A FIFO of (stamp_ns, item); items leave through `commit` once older than the tail."""

    def __init__(self, commit: Callable[[Item], None], tail_s: float = RUN_END_TAIL_S) -> None:
        """`commit(item)` writes an item for good."""
        self._commit = commit
        self._tail_ns = int(tail_s * 1e9)
        self._items: deque[tuple[int, Item]] = deque()
        self.newest_ns: int | None = None
        self.committed_ns: int | None = None  # stamp of the newest item written for good

    def __len__(self) -> int:
        """Items held back."""
        return len(self._items)

    def add(self, stamp_ns: int, item: Item) -> None:
        """Hold `item` back; commit what is now older than the tail."""
        self._items.append((stamp_ns, item))
        if self.newest_ns is None or stamp_ns > self.newest_ns:
            self.newest_ns = stamp_ns
        limit_ns = self.newest_ns - self._tail_ns
        while self._items and self._items[0][0] < limit_ns:
            self._pop_commit()

    def flush(self, end_ns: int | None = None) -> int:
        """Commit items stamped up to `end_ns` (None: all); drop the rest; return how many."""
        while self._items and (end_ns is None or self._items[0][0] <= end_ns):
            self._pop_commit()
        dropped = len(self._items)
        self._items.clear()
        return dropped

    def _pop_commit(self) -> None:
        stamp_ns, item = self._items.popleft()
        self.committed_ns = stamp_ns
        self._commit(item)
