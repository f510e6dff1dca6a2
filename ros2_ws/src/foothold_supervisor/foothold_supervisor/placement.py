"""Random start poses on the rim of a circle around the terrain centre, facing the centre."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from foothold_supervisor.errors import SupervisorConfigError

RIM_DIAMETER_M = 9.9  # thesis 3.1.4: 'on the rim of a circle with 9.9m diameter'


@dataclass(frozen=True)
class Placement:
    """A start pose in the world frame: position (m) and heading (rad, 0 faces +x)."""

    x_m: float
    y_m: float
    yaw_rad: float


def rim_placement(rng: np.random.Generator, rim_diameter_m: float = RIM_DIAMETER_M) -> Placement:
    """Draw a point uniformly on the rim around the world origin, yaw facing the origin."""
    if not rim_diameter_m > 0.0:
        raise SupervisorConfigError(
            f'rim_diameter_m={rim_diameter_m} must be > 0; the thesis uses {RIM_DIAMETER_M}.'
        )
    angle_rad = float(rng.uniform(-math.pi, math.pi))
    radius_m = 0.5 * rim_diameter_m
    # Facing the centre means heading along -(cos a, sin a), i.e. yaw = a + pi, wrapped.
    yaw_rad = math.atan2(-math.sin(angle_rad), -math.cos(angle_rad))
    return Placement(
        x_m=radius_m * math.cos(angle_rad), y_m=radius_m * math.sin(angle_rad), yaw_rad=yaw_rad
    )


class RimPlacer:
    """A seeded, repeatable sequence of rim placements (one per run)."""

    def __init__(self, seed: int | Sequence[int], rim_diameter_m: float = RIM_DIAMETER_M) -> None:
        """Store the diameter and seed a private generator (no global numpy state).

        A sequence seed, e.g. (campaign seed, run index), gives a run its own placements.
        """
        rim_placement(np.random.default_rng(0), rim_diameter_m)  # validate early
        self.rim_diameter_m = rim_diameter_m
        self._rng = np.random.default_rng(seed)

    def next(self) -> Placement:
        """Return the start pose of the next run."""
        return rim_placement(self._rng, self.rim_diameter_m)


def run_placer(
    campaign_seed: int, run_index: int, rim_diameter_m: float = RIM_DIAMETER_M
) -> RimPlacer:
    """The placements of run `run_index` of a campaign: its first is the run's start pose, the
    next ones replace refused resets. They depend on (seed, index) only, never on which graph
    or worker does the run."""
    return RimPlacer((campaign_seed, run_index), rim_diameter_m)
