"""Where each foot of a walk-eval trial went: stances, their travel, and why a run failed.

`GaitStanceLog` follows the gait's own phases (its swing leg, not the contact flag): a stance
of a foot runs from the gait's touchdown to its next lift-off. For each stance it keeps the
ball centre at touchdown and at lift-off (or at the run's end), how far it moved in total and
while the trunk shifted, whether it landed supported (the ball's support disc on one surface,
`foothold_sim.support.supported`) and whether it ended in a gap (`support.in_gap`).

`failure_cause` classifies a run that did not cross, from the stances of its last
`CAUSE_WINDOW_S` and the feet at its end (a local classification of this benchmark):

- `foot_in_gap`: a foot ends down in a gap (it stepped or slid into it);
- `edge_slip`: a recent stance that landed unsupported (on an edge) slid more than a heavy
  slip;
- `slip`: a recent stance slid more than a heavy slip on a supported foothold;
- `gait`: the run fell (roll/pitch, feet in the air, broken physics) with none of the above:
  the gait's own failure;
- `stalled`: it stopped without falling (no movement, terrain edge, time limit).

The first two are failures at a foothold: the ones a foothold scorer could prevent.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

HEAVY_SLIP_M = 0.02  # the contract's heavy-slip boundary (foothold_learning.contract)
CAUSE_WINDOW_S = 2.0  # stances that ended (or were open) this long before the end count
FOOTHOLD_CAUSES = ('foot_in_gap', 'edge_slip')
CAUSES = ('foot_in_gap', 'edge_slip', 'slip', 'gait', 'stalled')
FALL_STOPS = ('roll_pitch', 'feet_in_air', 'sim_unhealthy')


@dataclass
class Stance:
    """One stance of one foot (world frame, m, s)."""

    leg: int
    touchdown_s: float
    liftoff_s: float
    touchdown_m: list[float]
    liftoff_m: list[float]
    travel_m: float  # |lift-off - touchdown| of the ball centre (includes the ball's roll)
    contact_travel_m: float  # first to last loaded contact point: the slide on the ground
    path_m: float  # summed ball-centre motion over the stance
    shift_path_m: float  # of it, while the trunk shifted (all four feet down)
    landed_supported: bool
    ended_in_gap: bool
    first: bool  # the stance the run started with (placement, not a swing)

    def to_json(self) -> dict:
        """Plain dict for the results file."""
        return asdict(self)


class GaitStanceLog:
    """Feed `update` every state sample; `finish` closes the open stances."""

    def __init__(self, terrain, radius_m: float) -> None:
        """`terrain` a foothold_sim Terrain, `radius_m` the ball radius."""
        self.terrain = terrain
        self.radius_m = radius_m
        self.stances: list[Stance] = []
        self._open: list[dict | None] = [None] * 4
        self._last: list[list[float]] | None = None

    def _start(self, leg: int, time_s: float, foot: list[float], first: bool) -> None:
        self._open[leg] = {
            'leg': leg,
            'touchdown_s': time_s,
            'touchdown_m': list(foot),
            'path_m': 0.0,
            'shift_path_m': 0.0,
            'first': first,
            'contact_first': None,
            'contact_last': None,
        }

    def _close(self, leg: int, time_s: float, foot: list[float]) -> None:
        from foothold_sim.support import in_gap, supported

        rec = self._open[leg]
        self._open[leg] = None
        if rec is None:
            return
        down = np.array(rec['touchdown_m'])
        up = np.array(foot, dtype=np.float64)
        self.stances.append(
            Stance(
                leg=leg,
                touchdown_s=rec['touchdown_s'],
                liftoff_s=time_s,
                touchdown_m=rec['touchdown_m'],
                liftoff_m=up.tolist(),
                travel_m=float(np.linalg.norm(up - down)),
                contact_travel_m=_distance(rec['contact_first'], rec['contact_last']),
                path_m=rec['path_m'],
                shift_path_m=rec['shift_path_m'],
                landed_supported=bool(supported(self.terrain, down[:2], self.radius_m)[0]),
                ended_in_gap=bool(in_gap(self.terrain, up, self.radius_m)[0]),
                first=rec['first'],
            )
        )

    def update(
        self,
        time_s: float,
        swing_leg: int | None,
        shifting: bool,
        feet: list[list[float]],
        contacts: list[list[float] | None] | None = None,
    ) -> None:
        """One sample: the gait's swing leg (index or None), whether it shifts the trunk now,
        the four ball centres and the four contact points (None when a foot is unloaded)."""
        for leg in range(4):
            foot = feet[leg]
            rec = self._open[leg]
            if rec is not None and contacts is not None and contacts[leg] is not None:
                rec['contact_first'] = rec['contact_first'] or list(contacts[leg])
                rec['contact_last'] = list(contacts[leg])
            if leg == swing_leg:
                if rec is not None:
                    self._close(leg, time_s, foot)
                continue
            if rec is None:
                self._start(leg, time_s, foot, first=self._last is None)
            elif self._last is not None:
                step = math.dist(foot, self._last[leg])
                rec['path_m'] += step
                if shifting:
                    rec['shift_path_m'] += step
        self._last = [list(f) for f in feet]

    def finish(self, time_s: float, feet: list[list[float]]) -> None:
        """Close every open stance at the run's end."""
        for leg in range(4):
            self._close(leg, time_s, feet[leg])
        self._final = [list(f) for f in feet]

    def feet_in_gap_at_end(self) -> bool:
        """True when any foot ball ended the run in a gap."""
        from foothold_sim.support import in_gap

        final = getattr(self, '_final', None)
        return bool(final is not None and in_gap(self.terrain, final, self.radius_m).any())


def _distance(a: list[float] | None, b: list[float] | None) -> float:
    return float('nan') if a is None or b is None else math.dist(a, b)


def failure_cause(stop_reason: str, crossed: bool, tracker: GaitStanceLog, end_s: float) -> str:
    """Why a run that did not cross failed ('' when it crossed); see the module doc."""
    if crossed:
        return ''
    recent = [s for s in tracker.stances if s.liftoff_s >= end_s - CAUSE_WINDOW_S]
    if tracker.feet_in_gap_at_end() or any(s.ended_in_gap for s in recent):
        return 'foot_in_gap'
    slid = [s for s in recent if _slid(s)]
    if any(not s.landed_supported for s in slid):
        return 'edge_slip'
    if slid:
        return 'slip'
    if stop_reason in FALL_STOPS:
        return 'gait'
    return 'stalled'


def _slid(stance: Stance) -> bool:
    """The contact point moved more than a heavy slip (the ball centre when never loaded)."""
    travel = stance.contact_travel_m
    return (travel if travel == travel else stance.travel_m) > HEAVY_SLIP_M


def stance_summary(stances: list[Stance]) -> dict:
    """Per-trial numbers: stances (after the first), travel median/p90, shift path p90, and
    how many landed supported but ended in a gap."""
    walked = [s for s in stances if not s.first]
    travel = np.array([s.travel_m for s in walked])
    contact = np.array([s.contact_travel_m for s in walked])
    shift = np.array([s.shift_path_m for s in walked])
    landed = [s for s in walked if s.landed_supported]
    return {
        'stances': len(walked),
        'travel_m': travel.tolist(),
        'contact_travel_m': contact[np.isfinite(contact)].tolist(),
        'shift_path_m': shift.tolist(),
        'landed_supported': len(landed),
        'supported_to_gap': sum(s.ended_in_gap for s in landed),
        'start_unsupported': sum(not s.landed_supported for s in stances if s.first),
    }
