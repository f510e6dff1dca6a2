"""The robot supervisor's side of the lockstep protocol: what the simulator may advance to.

The supervisor grants "advance to sim time t" in windows of `window_s`, renewed from the
stamps of the states it has judged (never from wall time), so the grants, and with them the
sim time at which the simulator stops after a run's end, are the same on every machine. It
resets the robot only once the simulator is held at its last grant (docs/robot_supervisor.md).
"""

from __future__ import annotations

from foothold_supervisor.errors import SupervisorConfigError

GRANT_WINDOW_S = 1.0  # ours: 100 states at 100 Hz; renewed at half, ~50 ms of wall time at 10x
# Same-instant tolerance for stamps (whole physics steps of >= 0.5 ms; float round-off only).
TIME_TOLERANCE_S = 5e-5


class Clearance:
    """Grants of one simulator: the run's start time, the limit, the state stamps seen."""

    def __init__(self, window_s: float = GRANT_WINDOW_S) -> None:
        """No grant yet: a lockstep simulator stands at its start time."""
        if not window_s > 0.0:
            raise SupervisorConfigError(f'grant_window_s={window_s} must be > 0 s of sim time')
        self.window_s = window_s
        self.run_start_s = 0.0
        self.until_s: float | None = None
        self.granting = False
        self.last_stamp_s: float | None = None
        self.period_s: float | None = None

    def saw_state(self, stamp_s: float) -> None:
        """Note a received state (any run, any phase): gives the hold point and the period."""
        if self.last_stamp_s is not None and stamp_s > self.last_stamp_s:
            self.period_s = stamp_s - self.last_stamp_s
        self.last_stamp_s = stamp_s

    @property
    def sim_time_s(self) -> float:
        """Sim time of the newest state received (0 before any)."""
        return 0.0 if self.last_stamp_s is None else self.last_stamp_s

    def sim_held(self) -> bool:
        """True once the simulator cannot publish another state without a new grant."""
        if self.until_s is None:
            return True  # never granted: it stands where it started
        if self.last_stamp_s is None:
            return False
        period_s = self.period_s or 0.0
        return self.last_stamp_s + period_s > self.until_s + TIME_TOLERANCE_S

    def begin_run(self) -> float:
        """A run starts where the simulator is held; returns the first grant's limit."""
        self.run_start_s = self.sim_time_s
        self.until_s = self.run_start_s + self.window_s
        self.granting = True
        return self.until_s

    def judged(self, stamp_s: float) -> float | None:
        """The state at `stamp_s` passed: a new limit once half the window is used, else None."""
        if not self.granting or self.until_s is None:
            return None
        if stamp_s + TIME_TOLERANCE_S < self.until_s - 0.5 * self.window_s:
            return None
        self.until_s = stamp_s + self.window_s
        return self.until_s

    def end_run(self) -> None:
        """The run ended: no further grants; the simulator runs out its last window."""
        self.granting = False
