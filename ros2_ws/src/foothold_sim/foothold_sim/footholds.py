"""Footholds from a stream of RobotState: touchdown, lift-off and slip (thesis figure 2.1).

The slip of a foothold is the distance between the contact point at touchdown (first contact)
and at lift-off, taken as the last contact that still carried LIFTOFF_FORCE_N: a foot lifting
next to a step scrapes the step face for a few milliseconds with a few newtons, and that side
contact, centimetres from where the foot stood, is not slip. Plain Python; used by tests and
benches (the recorder applies the same rule to the recorded states).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from foothold_sim.robot_description import FOOT_IDS
from foothold_sim.state import RobotState, Vec3

CONTACT_GAP_S = 0.02  # contact lost for less than this does not end a stance (flicker)
LIFTOFF_FORCE_N = 10.0  # lift-off point: last contact carrying at least this force (~5 % of
# a stance leg's load); measured side scrapes at lift-off carry 1-7 N


@dataclass(frozen=True)
class Foothold:
    """One stance of one foot."""

    foot_id: str
    touchdown_time_s: float
    liftoff_time_s: float  # time of the lift-off point
    touchdown_position_m: Vec3  # contact point at the first contact
    liftoff_position_m: Vec3  # contact point at the last contact carrying LIFTOFF_FORCE_N
    slip_m: float  # |liftoff_position - touchdown_position|
    max_deviation_m: float  # largest distance of a loaded contact point from the touchdown point


class FootholdTracker:
    """Turn per-step foot contact states into completed Foothold records."""

    def __init__(self, contact_gap_s: float = CONTACT_GAP_S,
                 liftoff_force_n: float = LIFTOFF_FORCE_N) -> None:
        """Start with every foot in the air."""
        self.contact_gap_s = contact_gap_s
        self.liftoff_force_n = liftoff_force_n
        self._open: dict[str, dict] = {}

    def update(self, state: RobotState) -> list[Foothold]:
        """Feed one state; return the footholds whose lift-off this state confirmed."""
        done = []
        for foot in state.feet:
            current = self._open.get(foot.foot_id)
            if foot.in_contact:
                point = foot.contact_position_m
                if current is None:
                    current = self._open[foot.foot_id] = {
                        'td_t': state.time_s, 'td_p': point, 'last_t': state.time_s,
                        'lo_t': state.time_s, 'lo_p': point, 'dev': 0.0}
                current['last_t'] = state.time_s
                if math.hypot(*foot.contact_force_n) >= self.liftoff_force_n:
                    current['lo_t'], current['lo_p'] = state.time_s, point
                    current['dev'] = max(current['dev'], math.dist(point, current['td_p']))
            elif current is not None and state.time_s - current['last_t'] >= self.contact_gap_s:
                done.append(self._close(foot.foot_id))
        return done

    def flush(self) -> list[Foothold]:
        """Close the stances still open (end of a run)."""
        return [self._close(foot_id) for foot_id in FOOT_IDS if foot_id in self._open]

    def _close(self, foot_id: str) -> Foothold:
        """Finish the open stance of `foot_id`."""
        c = self._open.pop(foot_id)
        return Foothold(foot_id=foot_id, touchdown_time_s=c['td_t'], liftoff_time_s=c['lo_t'],
                        touchdown_position_m=c['td_p'], liftoff_position_m=c['lo_p'],
                        slip_m=math.dist(c['td_p'], c['lo_p']), max_deviation_m=c['dev'])
