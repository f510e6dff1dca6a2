"""The crawl on a 15 deg plane in PyBullet: the slope posture walks uphill with every stance leg
in reach, the level posture does not get there (docs/closed_loop.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet
import pytest

from foothold_sim.gait import GaitConfig
from foothold_sim.terrain import Terrain
from foothold_sim.world import SimWorld

SLOPE_DEG = 15.0
PLANE_SIZE_PX = 513  # 5.12 m at 1 cm
START_X_M = -1.5
STAND_S = 2.0  # walk-eval's stand before walking
WALK_S = 16.0  # 0.9 m at the crawl's 0.057 m/s
COMMAND_MPS = 0.15  # the supervisor's command; the crawl clips it
STATE_PERIOD_S = 0.01
MIN_UPHILL_M = 0.6
MAX_TILT_DEG = 40.0  # the robot supervisor's fall limit (roll or pitch)
PITCH_TOLERANCE_DEG = 5.0  # slope posture: trunk pitched with the plane within this
MAX_LEG_M = 0.41  # hip to foot-ball centre of a loaded leg: 1 cm short of a straight leg
MIN_FEET_DOWN = 3  # a static crawl has at least three feet on the ground


def tilted_plane(slope_deg: float) -> Terrain:
    """A plane rising along +x, as `foothold terrain generate --slope-deg` tilts its terrains."""
    x_m = (np.arange(PLANE_SIZE_PX) - (PLANE_SIZE_PX - 1) / 2.0) * 0.01
    heights = np.tile(math.tan(math.radians(slope_deg)) * x_m, (PLANE_SIZE_PX, 1))
    return Terrain('plane', heights - heights.min(), 0.01)


@dataclass
class UphillWalk:
    """What the robot did: distance along +x, extremes of attitude, legs and contacts."""

    uphill_m: float
    fell: bool
    max_roll_deg: float
    min_pitch_deg: float
    max_pitch_deg: float
    max_loaded_leg_m: float
    min_feet_down: int


def walk_uphill(posture: str) -> UphillWalk:
    """Stand, then walk up the plane; stop at a fall (roll or pitch over 40 deg)."""
    with SimWorld(tilted_plane(SLOPE_DEG), gait_config=GaitConfig(posture=posture)) as world:
        world.reset_robot(START_X_M, 0.0, 0.0)
        hips = world.gait.kin.hips
        steps = round(STATE_PERIOD_S / world.config.timestep_s)
        rolls, pitches, legs, feet_down = [], [], [], []
        fell = False
        x_m = START_X_M
        for k in range(round((STAND_S + WALK_S) / STATE_PERIOD_S)):
            if k * STATE_PERIOD_S >= STAND_S:
                world.set_command(COMMAND_MPS)
            world.step(steps)
            state = world.state()
            roll, pitch, _ = pybullet.getEulerFromQuaternion(state.base_orientation_xyzw)
            rotation = np.array(pybullet.getMatrixFromQuaternion(state.base_orientation_xyzw))
            hips_world = np.array(state.base_position_m) + hips @ rotation.reshape(3, 3).T
            down = [i for i, foot in enumerate(state.feet) if foot.in_contact]
            feet = np.array([foot.foot_position_m for foot in state.feet])
            rolls.append(math.degrees(roll))
            pitches.append(math.degrees(pitch))
            legs.append(max(np.linalg.norm(hips_world[down] - feet[down], axis=1), default=0.0))
            feet_down.append(len(down))
            x_m = state.base_position_m[0]
            if max(abs(rolls[-1]), abs(pitches[-1])) > MAX_TILT_DEG:
                fell = True
                break
    walking = slice(round(STAND_S / STATE_PERIOD_S), None)  # after the stand: feet have landed
    return UphillWalk(
        uphill_m=x_m - START_X_M,
        fell=fell,
        max_roll_deg=max(map(abs, rolls)),
        min_pitch_deg=min(pitches[walking], default=math.nan),
        max_pitch_deg=max(pitches[walking], default=math.nan),
        max_loaded_leg_m=max(legs),
        min_feet_down=min(feet_down[walking], default=0),
    )


@pytest.fixture(scope='module')
def walks() -> dict[str, UphillWalk]:
    return {posture: walk_uphill(posture) for posture in ('slope', 'level')}


def test_slope_posture_walks_up_15_deg_with_every_leg_in_reach(walks):
    walk = walks['slope']
    assert not walk.fell
    assert walk.uphill_m > MIN_UPHILL_M
    assert walk.max_roll_deg < PITCH_TOLERANCE_DEG
    nose_up = -SLOPE_DEG  # ZYX pitch < 0 is nose up
    assert nose_up - PITCH_TOLERANCE_DEG < walk.min_pitch_deg
    assert walk.max_pitch_deg < nose_up + PITCH_TOLERANCE_DEG
    assert walk.max_loaded_leg_m < MAX_LEG_M
    assert walk.min_feet_down >= MIN_FEET_DOWN


def test_level_posture_does_not_walk_up_15_deg(walks):
    walk = walks['level']
    assert walk.fell or walk.uphill_m < MIN_UPHILL_M
    assert walk.max_loaded_leg_m > MAX_LEG_M or walk.min_feet_down < MIN_FEET_DOWN
