"""Keep simulation time at a chosen multiple of wall time (0: as fast as possible)."""

from __future__ import annotations

import time
from collections.abc import Callable

# Re-anchor after falling this far behind (a pause, a slow subscriber): never "catch up".
MAX_LAG_S = 0.5


MAX_REAL_TIME_FACTOR = 1000.0  # the simulator's parameter range


def checked_real_time_factor(value: object) -> float:
    """A real-time factor in [0, MAX_REAL_TIME_FACTOR]; ValueError naming the bad value."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f'real_time_factor must be a number, got {value!r}')
    factor = float(value)
    if not 0.0 <= factor <= MAX_REAL_TIME_FACTOR:  # also refuses NaN
        raise ValueError(
            f'real_time_factor {factor} is outside [0, {MAX_REAL_TIME_FACTOR:g}];'
            ' use 0 for as fast as possible or a positive multiple of real time'
        )
    return factor


class RealTimePacer:
    """Sleeps so that sim time advances `real_time_factor` times as fast as wall time."""

    def __init__(
        self,
        real_time_factor: float,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self._clock, self._sleep = clock, sleep
        self.set_factor(real_time_factor)

    def set_factor(self, real_time_factor: float) -> None:
        """Change the factor; the pace restarts from now."""
        if real_time_factor < 0:
            raise ValueError(
                f'real_time_factor {real_time_factor} < 0; use 0 for as fast as '
                'possible or a positive multiple of real time'
            )
        self.factor = real_time_factor
        self._anchor: tuple[float, float] | None = None

    def wait(self, sim_time_s: float) -> None:
        """Block until wall time has caught up with `sim_time_s` at the chosen factor."""
        if self.factor == 0:
            return
        now = self._clock()
        if self._anchor is None:
            self._anchor = (now, sim_time_s)
            return
        wall0, sim0 = self._anchor
        due = wall0 + (sim_time_s - sim0) / self.factor
        if due > now:
            self._sleep(due - now)
        elif now - due > MAX_LAG_S:
            self._anchor = (now, sim_time_s)
