"""The simulator's side of the lockstep protocol: never step past what was cleared.

The robot supervisor judges every state of a run; it grants "advance to sim time t" in
windows, and ends a run at a state it has seen. Without the gate the simulator runs ahead
while the supervisor decides, so how long a run lasts, and what its last samples are, depend
on CPU speed. With it, every decision falls at the same sim time whatever the machine
(docs/simulator.md, "Lockstep").

Plain Python so the node only needs a hook in its step loop and its reset callback.
"""

from __future__ import annotations

from dataclasses import dataclass

# Two sim times closer than this are the same instant: stamps are whole physics steps
# (>= 0.5 ms), so a tenth of the smallest step absorbs float round-off only.
TIME_TOLERANCE_S = 5e-5


@dataclass(frozen=True)
class Grant:
    """One clearance: the run it belongs to (by its start time), its end and its command."""

    run_start_s: float
    until_s: float
    speed_mps: float
    yaw_rate_radps: float


class LockstepGate:
    """Holds the simulator at a reset until a grant of that run arrives, and at each limit.

    `enabled=False` is the free-running simulator of before: it always may step, and takes
    its commands from cmd_vel.
    """

    def __init__(self, enabled: bool, time_s: float = 0.0, min_subscribers: int = 0) -> None:
        """Start held at `time_s` (the simulator has not been cleared for anything yet).

        `min_subscribers`: states go out only once that many readers are matched (the robot
        supervisor and the recorder), or a run's first states could reach only one of them.
        """
        self.enabled = enabled
        self.min_subscribers = min_subscribers
        self.held_at_s = time_s
        self.until_s = time_s
        self.command: tuple[float, float] = (0.0, 0.0)
        self.grants_taken = 0
        self.grants_stale = 0

    @property
    def takes_cmd_vel(self) -> bool:
        """Whether cmd_vel drives the robot (only when free-running: grants carry it else)."""
        return not self.enabled

    def may_advance(self, next_time_s: float, subscribers: int = 0) -> bool:
        """True if the state at `next_time_s` is cleared and enough readers are matched."""
        return not self.enabled or (
            next_time_s <= self.until_s + TIME_TOLERANCE_S and subscribers >= self.min_subscribers
        )

    def on_reset(self, time_s: float) -> None:
        """The robot was reset at `time_s`: hold until a grant for the new run arrives."""
        self.held_at_s = self.until_s = time_s
        self.command = (0.0, 0.0)

    def on_grant(self, grant: Grant) -> bool:
        """Take a grant of the current run; False (ignored) for one of an earlier run."""
        if abs(grant.run_start_s - self.held_at_s) > TIME_TOLERANCE_S:
            self.grants_stale += 1
            return False
        self.until_s = max(self.until_s, grant.until_s)
        self.command = (grant.speed_mps, grant.yaw_rate_radps)
        self.grants_taken += 1
        return True
