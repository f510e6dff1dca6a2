"""Timing of bag playback without ROS: when each message of a bag is due on the wall clock."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class PlaybackClock:
    """Maps bag log times to wall times for a rate factor (1.0 original, 0 as fast as possible)."""

    rate: float
    first_log_ns: int | None = None
    start_wall_s: float = 0.0

    def __post_init__(self) -> None:
        if self.rate < 0:
            raise ValueError(
                f'rate {self.rate} is negative; use 1.0 for original timing, '
                '0 for as fast as the subscribers allow'
            )

    def delay_s(self, log_time_ns: int, now_wall_s: float) -> float:
        """Seconds to wait before publishing a message logged at `log_time_ns`."""
        if self.first_log_ns is None:
            self.first_log_ns, self.start_wall_s = log_time_ns, now_wall_s
        if self.rate == 0:
            return 0.0
        due = self.start_wall_s + (log_time_ns - self.first_log_ns) * 1e-9 / self.rate
        return max(0.0, due - now_wall_s)
