"""Wait on a condition, never on a fixed sleep: tests run on a loaded 2-core machine."""

from __future__ import annotations

import time
from collections.abc import Callable

# Generous: four test sessions may share two cores; a passing test returns as soon as it can.
WAIT_S = 30.0
POLL_S = 0.02


def wait_until(
    condition: Callable[[], object], timeout_s: float = WAIT_S, poll_s: float = POLL_S
) -> bool:
    """Poll `condition` on the wall clock until it holds or `timeout_s` passes; its last value."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(poll_s)
    return bool(condition())
