"""The robot walking the crawl gait for a minute straight on flat ground.

Slip labels on rough terrain are tested downstream, through the recorder and the label
contract (tests/test_rough_walk_labels.py).
"""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from foothold_sim.terrain import Terrain
from foothold_sim.world import SimWorld

WALK_S = 60.0
SPEED_MPS = 0.05  # below the stride limit of the gait (0.16 m per 2.8 s cycle)
HEADING_ERROR_BOUND_DEG = 10.0
LATERAL_DEVIATION_BOUND_M = 0.10
MIN_DISTANCE_M = 2.0  # in 60 s
MAX_TILT_DEG = 20.0  # roll / pitch while walking
STATE_EVERY_STEPS = 2  # read the state at 200 Hz


def walk(world: SimWorld, x: float, y: float, yaw: float) -> np.ndarray:
    """Place, settle, walk WALK_S; return trunk poses (t, x, y, roll, pitch, yaw) at 200 Hz."""
    world.reset_robot(x, y, yaw)
    world.set_command(0.0)
    world.step(200)
    world.set_command(SPEED_MPS)
    poses = []
    for _ in range(int(WALK_S / world.config.timestep_s / STATE_EVERY_STEPS)):
        world.step(STATE_EVERY_STEPS)
        state = world.state()
        if len(poses) % 50 == 0:
            ok, reason = world.health()
            assert ok, reason
        roll, pitch, heading = pybullet.getEulerFromQuaternion(state.base_orientation_xyzw)
        poses.append((state.time_s, *state.base_position_m[:2], roll, pitch, heading))
    return np.array(poses)


@pytest.mark.slow
def test_walks_a_straight_line_on_flat_ground():
    with SimWorld(Terrain.flat(513)) as world:
        poses = walk(world, -1.5, 0.3, 0.0)
        assert world.ground.moves >= 1  # the heightfield window followed the robot
    heading_error = np.degrees(np.abs(poses[:, 5]))
    assert heading_error.max() < HEADING_ERROR_BOUND_DEG
    assert np.abs(poses[:, 2] - 0.3).max() < LATERAL_DEVIATION_BOUND_M
    assert poses[-1, 1] - (-1.5) > MIN_DISTANCE_M
    assert np.degrees(np.abs(poses[:, 3:5])).max() < MAX_TILT_DEG
    assert world.gait.touchdown_timeouts == 0
