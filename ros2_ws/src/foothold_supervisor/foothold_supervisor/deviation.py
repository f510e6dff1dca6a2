"""Detect the 'major deviations' that end a run (thesis 3.1.4) from a stream of state samples.

All durations are measured on the samples' stamps (sim time), never on the wall clock.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from foothold_supervisor.errors import SupervisorConfigError


class StopReason(StrEnum):
    """Why a run ended; the string goes into StopRecording.reason and the run's metadata."""

    SIM_UNHEALTHY = 'sim_unhealthy'  # QuadrupedState.status was not STATUS_OK
    ROLL_PITCH = 'roll_pitch'  # |roll| or |pitch| above the limit
    TERRAIN_EDGE = 'terrain_edge'  # body or a foot within the confinement margin of the edge
    FEET_IN_AIR = 'feet_in_air'  # more than two feet off the ground, for longer than debounce
    NO_MOVEMENT = 'no_movement'  # body stayed within a small distance for too long


@dataclass(frozen=True)
class DeviationThresholds:
    """Limits of a normal run. Field names are also the node's parameter names."""

    max_roll_pitch_deg: float = 40.0  # thesis 3.1.4: 'bigger than 40 degrees'
    max_feet_in_air: int = 2  # thesis 3.1.4: 'more than two feet in the air'
    # Ours: a crawl swing lifts one foot and contacts flicker; only a lasting loss counts.
    feet_in_air_debounce_s: float = 0.5
    edge_margin_m: float = 0.2  # thesis 3.1.4: 'within a 0.2 m confinement boundary'
    no_movement_timeout_s: float = 15.0  # thesis 3.1.4: 'no movement for more than 15 seconds'
    # Ours: 'movement' means leaving a disc of this radius (walking at 0.15 m/s leaves it in
    # a third of a second; standing jitter stays in it).
    no_movement_distance_m: float = 0.05
    # Ours: after a reset the robot is dropped onto the terrain; nothing but sim health is
    # checked until it has landed.
    settle_time_s: float = 2.0

    def __post_init__(self) -> None:
        """Refuse thresholds that could never or would always trigger."""
        problems = [
            f'{f.name}={getattr(self, f.name)} must be >= 0'
            for f in dataclasses.fields(self)
            if getattr(self, f.name) < 0
        ]
        if not 0.0 < self.max_roll_pitch_deg <= 180.0:
            problems.append(f'max_roll_pitch_deg={self.max_roll_pitch_deg} must be in (0, 180]')
        if not 0 <= self.max_feet_in_air < 4:
            problems.append(f'max_feet_in_air={self.max_feet_in_air} must be in 0..3')
        if self.no_movement_timeout_s <= 0.0:
            problems.append(f'no_movement_timeout_s={self.no_movement_timeout_s} must be > 0')
        if problems:
            raise SupervisorConfigError(
                'invalid deviation thresholds: ' + '; '.join(problems) + '. Fix the parameters.'
            )


@dataclass(frozen=True)
class StateSample:
    """The part of one QuadrupedState the monitor needs (world frame, sim stamp)."""

    stamp_s: float
    status_ok: bool
    x_m: float
    y_m: float
    orientation_xyzw: tuple[float, float, float, float]
    feet_in_contact: tuple[bool, ...]
    # Foot positions (x, y): the feet reach ~0.3 m ahead of the body, so a body-only check
    # would let the front feet step off the terrain before the margin is reached.
    feet_xy_m: tuple[tuple[float, float], ...] = ()

    @classmethod
    def of_sim_state(cls, state: Any, status_ok: bool = True) -> StateSample:
        """From a foothold_sim SimWorld state, for runs judged in-process without ROS."""
        return cls(
            stamp_s=state.time_s,
            status_ok=status_ok,
            x_m=state.base_position_m[0],
            y_m=state.base_position_m[1],
            orientation_xyzw=state.base_orientation_xyzw,
            feet_in_contact=tuple(f.in_contact for f in state.feet),
            feet_xy_m=tuple(f.contact_position_m[:2] for f in state.feet),
        )


def roll_pitch_rad(x: float, y: float, z: float, w: float) -> tuple[float, float]:
    """Roll and pitch (Z-Y-X Euler angles, so independent of the heading) of a quaternion."""
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if norm == 0.0:
        return math.nan, math.nan
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return roll, pitch


class DeviationMonitor:
    """Feed it the samples of one run; it returns the first deviation it sees, or None."""

    def __init__(
        self, thresholds: DeviationThresholds, half_extent_x_m: float, half_extent_y_m: float
    ) -> None:
        """Store the limits and the terrain's half extents (the edge is at +-half extent)."""
        self.thresholds = thresholds
        self.half_extent_x_m = half_extent_x_m
        self.half_extent_y_m = half_extent_y_m
        self._max_tilt_rad = math.radians(thresholds.max_roll_pitch_deg)
        self.begin_run()

    def begin_run(self) -> None:
        """Forget the previous run; the next sample's stamp starts the settle time."""
        self._start_s: float | None = None
        self._last_s: float | None = None
        self._feet_lost_since_s: float | None = None
        self._anchor: tuple[float, float, float] | None = None  # x_m, y_m, stamp_s

    def update(self, sample: StateSample) -> StopReason | None:
        """Account for one sample; return the reason the run must end, or None."""
        if not sample.status_ok:
            return StopReason.SIM_UNHEALTHY
        if self._last_s is not None and sample.stamp_s < self._last_s:
            self.begin_run()  # sim time went backwards (simulator restarted): start over
        self._last_s = sample.stamp_s
        if self._start_s is None:
            self._start_s = sample.stamp_s
        if sample.stamp_s - self._start_s < self.thresholds.settle_time_s:
            return None
        return (
            self._check_tilt(sample)
            or self._check_edge(sample)
            or self._check_feet(sample)
            or self._check_movement(sample)
        )

    def _check_tilt(self, sample: StateSample) -> StopReason | None:
        """Roll or pitch beyond the limit (a NaN orientation counts as beyond)."""
        roll, pitch = roll_pitch_rad(*sample.orientation_xyzw)
        if not (abs(roll) <= self._max_tilt_rad and abs(pitch) <= self._max_tilt_rad):
            return StopReason.ROLL_PITCH
        return None

    def _check_edge(self, sample: StateSample) -> StopReason | None:
        """Body or a foot inside the confinement margin along the terrain's border."""
        margin_m = self.thresholds.edge_margin_m
        for x_m, y_m in ((sample.x_m, sample.y_m), *sample.feet_xy_m):
            if (
                abs(x_m) > self.half_extent_x_m - margin_m
                or abs(y_m) > self.half_extent_y_m - margin_m
            ):
                return StopReason.TERRAIN_EDGE
        return None

    def _check_feet(self, sample: StateSample) -> StopReason | None:
        """Too many feet in the air for longer than the debounce time."""
        in_air = sum(1 for contact in sample.feet_in_contact if not contact)
        if in_air <= self.thresholds.max_feet_in_air:
            self._feet_lost_since_s = None
            return None
        if self._feet_lost_since_s is None:
            self._feet_lost_since_s = sample.stamp_s
        if sample.stamp_s - self._feet_lost_since_s > self.thresholds.feet_in_air_debounce_s:
            return StopReason.FEET_IN_AIR
        return None

    def _check_movement(self, sample: StateSample) -> StopReason | None:
        """Body has not left a small disc for longer than the no-movement timeout."""
        if self._anchor is None:
            self._anchor = (sample.x_m, sample.y_m, sample.stamp_s)
            return None
        x0_m, y0_m, since_s = self._anchor
        if math.hypot(sample.x_m - x0_m, sample.y_m - y0_m) > (
            self.thresholds.no_movement_distance_m
        ):
            self._anchor = (sample.x_m, sample.y_m, sample.stamp_s)
            return None
        if sample.stamp_s - since_s > self.thresholds.no_movement_timeout_s:
            return StopReason.NO_MOVEMENT
        return None
