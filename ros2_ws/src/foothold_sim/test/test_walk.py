"""The robot walking the crawl gait for a minute: straight on flat ground, slipping on rough."""

from __future__ import annotations

import math

import numpy as np
import pybullet

from foothold_sim.footholds import FootholdTracker
from foothold_sim.terrain import Terrain, TerrainConfig, generate_terrain
from foothold_sim.world import SimWorld

WALK_S = 60.0
SPEED_MPS = 0.05  # below the stride limit of the gait (0.16 m per 2.8 s cycle)
HEADING_ERROR_BOUND_DEG = 10.0
LATERAL_DEVIATION_BOUND_M = 0.10
MIN_DISTANCE_M = 2.0  # in 60 s
MAX_TILT_DEG = 20.0  # roll / pitch while walking
SLIP_THRESHOLD_M = 0.02  # thesis chapter 4: "slip more than 2 cm"
STATE_EVERY_STEPS = 2  # read the state at 200 Hz


def walk(world: SimWorld, x: float, y: float, yaw: float) -> tuple[np.ndarray, list]:
    """Place, settle, walk WALK_S; return trunk poses (t, x, y, roll, pitch, yaw) sampled at
    200 Hz and the completed footholds."""
    tracker = FootholdTracker()
    footholds = []
    world.reset_robot(x, y, yaw)
    world.set_command(0.0)
    world.step(200)
    world.set_command(SPEED_MPS)
    poses = []
    for _ in range(int(WALK_S / world.config.timestep_s / STATE_EVERY_STEPS)):
        world.step(STATE_EVERY_STEPS)
        state = world.state()
        footholds += tracker.update(state)
        if len(poses) % 50 == 0:
            ok, reason = world.health()
            assert ok, reason
        roll, pitch, heading = pybullet.getEulerFromQuaternion(state.base_orientation_xyzw)
        poses.append((state.time_s, *state.base_position_m[:2], roll, pitch, heading))
    return np.array(poses), footholds


def test_walks_a_straight_line_on_flat_ground():
    with SimWorld(Terrain.flat(513)) as world:
        poses, _ = walk(world, -1.5, 0.3, 0.0)
        assert world.ground.moves >= 1  # the heightfield window followed the robot
    heading_error = np.degrees(np.abs(poses[:, 5]))
    assert heading_error.max() < HEADING_ERROR_BOUND_DEG
    assert np.abs(poses[:, 2] - 0.3).max() < LATERAL_DEVIATION_BOUND_M
    assert poses[-1, 1] - (-1.5) > MIN_DISTANCE_M
    assert np.degrees(np.abs(poses[:, 3:5])).max() < MAX_TILT_DEG
    assert world.gait.touchdown_timeouts == 0


def test_footholds_slip_on_rough_terrain(record_property):
    # Steps in smaller patches than the default: more edges, so more slips per minute.
    terrain = generate_terrain(TerrainConfig(size_px=513, step_sigma_px=15.0), seed=8)
    footholds = []
    with SimWorld(terrain) as world:
        for start_y, yaw in ((-0.6, 0.0), (0.6, math.pi)):
            footholds += walk(world, -1.3 * math.cos(yaw), start_y, yaw)[1]
    slips = np.array([f.slip_m for f in footholds])
    share = float(np.mean(slips > SLIP_THRESHOLD_M))
    record_property('footholds', len(slips))
    record_property('slip_share_over_2cm', share)
    print(f'{len(slips)} footholds, {100 * share:.1f} % slip > 2 cm, '
          f'median {1000 * np.median(slips):.1f} mm, max {1000 * slips.max():.1f} mm')
    assert len(slips) >= 60
    assert 0.0 < share < 0.25
