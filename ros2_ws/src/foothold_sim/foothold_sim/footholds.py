"""Footholds from a stream of RobotState: touchdown, lift-off and slip (thesis figure 2.1).

The slip of a foothold is the distance between the contact point at touchdown and at lift-off.
Plain Python; used by tests and benches (the recorder keeps its own copy of the rule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from foothold_sim.robot_description import FOOT_IDS
from foothold_sim.state import RobotState, Vec3

CONTACT_GAP_S = 0.02  # contact lost for less than this does not end a stance (flicker)


@dataclass(frozen=True)
class Foothold:
    """One stance of one foot."""

    foot_id: str
    touchdown_time_s: float
    liftoff_time_s: float
    touchdown_position_m: Vec3  # contact point at the first contact
    liftoff_position_m: Vec3  # contact point at the last contact
    slip_m: float  # |liftoff_position - touchdown_position|
    max_deviation_m: float  # largest distance of any contact point from the touchdown point


class FootholdTracker:
    """Turn per-step foot contact states into completed Foothold records."""

    def __init__(self, contact_gap_s: float = CONTACT_GAP_S) -> None:
        """Start with every foot in the air."""
        self.contact_gap_s = contact_gap_s
        self._open: dict[str, dict] = {}

    def update(self, state: RobotState) -> list[Foothold]:
        """Feed one state; return the footholds whose lift-off this state confirmed."""
        done = []
        for foot in state.feet:
            current = self._open.get(foot.foot_id)
            if foot.in_contact:
                if current is None:
                    self._open[foot.foot_id] = {
                        'td_t': state.time_s, 'td_p': foot.contact_position_m,
                        'last_t': state.time_s, 'last_p': foot.contact_position_m, 'dev': 0.0}
                else:
                    current['last_t'] = state.time_s
                    current['last_p'] = foot.contact_position_m
                    current['dev'] = max(current['dev'],
                                         math.dist(foot.contact_position_m, current['td_p']))
            elif current is not None and state.time_s - current['last_t'] >= self.contact_gap_s:
                done.append(self._close(foot.foot_id))
        return done

    def flush(self) -> list[Foothold]:
        """Close the stances still open (end of a run)."""
        return [self._close(foot_id) for foot_id in FOOT_IDS if foot_id in self._open]

    def _close(self, foot_id: str) -> Foothold:
        """Finish the open stance of `foot_id`."""
        c = self._open.pop(foot_id)
        return Foothold(foot_id=foot_id, touchdown_time_s=c['td_t'], liftoff_time_s=c['last_t'],
                        touchdown_position_m=c['td_p'], liftoff_position_m=c['last_p'],
                        slip_m=math.dist(c['td_p'], c['last_p']), max_deviation_m=c['dev'])
