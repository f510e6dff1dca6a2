"""Spin an rclpy EventsExecutor in time slices instead of one callback per call.

`spin_once` serves one event per call, so a node receiving 1-2 kHz of states pays the call,
its GIL hand-over and a `context.ok()` check per message (measured here: 95 us of process
CPU per 1.2 kB raw message against 61-73 us in slices). In this Jazzy wheel `spin()` takes
no timeout and never returns to see a shutdown (its comment in the nodes), but
`spin_until_future_complete` with a timeout serves every event of the slice, timers and
SIGINT included. A new future per slice: the executor adds a done callback to it each call.
"""

from __future__ import annotations

from typing import Any

# Wall time of one slice: how late a shutdown is noticed, at most.
SPIN_SLICE_S = 0.5


def spin_events(executor: Any, slice_s: float = SPIN_SLICE_S) -> None:
    """Serve callbacks in slices of `slice_s` until the executor's context shuts down.

    Raises what the executor raises (KeyboardInterrupt, ExternalShutdownException) for the
    caller's shutdown handling.
    """
    from rclpy.task import Future  # the package itself needs no rclpy

    while executor.context.ok():
        executor.spin_until_future_complete(Future(), timeout_sec=slice_s)
