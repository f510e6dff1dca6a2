"""Live count of touchdowns in the run in progress, for the status file's progress figure."""

from __future__ import annotations

from collections.abc import Sequence


class TouchdownCounter:
    """Counts feet going from air to contact; the recorder's count replaces it at stop."""

    def __init__(self) -> None:
        self.count = 0
        self._last: tuple[bool, ...] | None = None

    def reset(self) -> None:
        """Forget the run: zero touchdowns, no previous contact state."""
        self.count = 0
        self._last = None

    def update(self, in_contact: Sequence[bool]) -> None:
        """Add the touchdowns between the previous sample and this one."""
        current = tuple(in_contact)
        if self._last is not None:
            self.count += sum(now and not before for before, now in zip(self._last, current))
        self._last = current
