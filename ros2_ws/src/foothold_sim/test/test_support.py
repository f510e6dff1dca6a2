"""Support from the height map: stone tops are supported, edges and gaps are not, and a run
never starts with a foot over a gap (planted stones and a planted gap, real PyBullet)."""

from __future__ import annotations

import numpy as np
import pytest

from foothold_sim.errors import SimulationError
from foothold_sim.gait import CrawlGait
from foothold_sim.support import (
    SUPPORT_TOLERANCE_M,
    in_gap,
    nearest_supported_start,
    start_supported,
    supported,
)
from foothold_sim.terrain import Terrain
from foothold_sim.world import SimWorld

RADIUS_M = 0.025
DEPTH_M = 0.12
SIZE_PX = 301  # 3 m at 1 cm


def _x_m() -> np.ndarray:
    return (np.arange(SIZE_PX) - (SIZE_PX - 1) / 2) * 0.01


def gap_terrain(gap_x_m: tuple[float, float]) -> Terrain:
    """Flat ground with one 12 cm deep trench across y between the two x values."""
    heights = np.zeros((SIZE_PX, SIZE_PX), np.float32)
    x = _x_m()
    heights[:, (x >= gap_x_m[0]) & (x <= gap_x_m[1])] = -DEPTH_M
    return Terrain('gap', heights, 0.01)


def test_a_stone_top_is_supported_and_its_edge_and_the_gap_are_not():
    terrain = gap_terrain((0.0, 0.10))
    points = np.array([[-0.2, 0.0], [-0.01, 0.0], [0.05, 0.0], [0.2, 0.0]])
    # The edge disc spans the 12 cm drop; the gap floor is one surface, but both rims stand
    # 12 cm over it within 10 cm: a gap.
    assert supported(terrain, points, RADIUS_M).tolist() == [True, False, False, True]
    ball = np.array([[-0.2, 0.0, RADIUS_M], [0.05, 0.0, -DEPTH_M + RADIUS_M]])
    assert in_gap(terrain, ball, RADIUS_M).tolist() == [False, True]
    # A ball resting on the rim is not in the gap, one that slid in against its wall is.
    rim_and_wall = np.array([[-0.03, 0.0, RADIUS_M], [0.03, 0.0, -DEPTH_M + RADIUS_M]])
    assert in_gap(terrain, rim_and_wall, RADIUS_M).tolist() == [False, True]


def test_a_wide_trench_is_lower_ground_and_a_lower_stair_is_no_gap():
    wide = gap_terrain((0.0, 0.40))  # rims 20 cm from its middle: beyond GAP_REACH_M
    assert supported(wide, [[0.2, 0.0]], RADIUS_M)[0]
    x = _x_m()
    stair = np.tile(np.where(x > 0.0, 0.08, 0.0), (SIZE_PX, 1)).astype(np.float32)
    foot = np.array([[-0.04, 0.0, RADIUS_M]])  # on the lower step, 4 cm from the riser
    assert not in_gap(Terrain('stair', stair, 0.01), foot, RADIUS_M)[0]


def test_a_gentle_slope_is_one_surface_and_a_riser_is_not():
    x = _x_m()
    ramp = np.tile(np.tan(np.radians(20.0)) * x, (SIZE_PX, 1)).astype(np.float32)
    step = np.tile(np.where(x > 0.0, 0.05, 0.0), (SIZE_PX, 1)).astype(np.float32)
    assert supported(Terrain('ramp', ramp, 0.01), [[0.3, 0.0]], RADIUS_M)[0]
    assert not supported(Terrain('step', step, 0.01), [[0.0, 0.0]], RADIUS_M)[0]
    assert SUPPORT_TOLERANCE_M < 0.05


def test_the_nearest_supported_start_moves_the_feet_off_the_gap():
    terrain = gap_terrain((0.22, 0.30))  # under the front feet of a start at the origin
    feet = CrawlGait().nominal_feet_m
    assert not start_supported(terrain, feet, 0.0, 0.0, 0.0, RADIUS_M).all()
    found = nearest_supported_start(terrain, feet, 0.0, 0.0, 0.0, RADIUS_M)
    assert found is not None
    assert start_supported(terrain, feet, *found, 0.0, RADIUS_M).all()
    assert np.hypot(*found) < 0.15  # the nearest, not any


def test_reset_refuses_a_start_over_a_gap_and_accepts_the_supported_one():
    terrain = gap_terrain((0.22, 0.30))
    with SimWorld(terrain) as world:
        with pytest.raises(SimulationError, match=r'foot (LF, RF|RF, LF) would stand over a gap'):
            world.reset_robot(0.0, 0.0, 0.0)
        feet = world.gait.nominal_feet_m
        x, y = nearest_supported_start(terrain, feet, 0.0, 0.0, 0.0, RADIUS_M)
        world.reset_robot(x, y, 0.0)
        world.step(400)  # 1 s standing: every foot on the ground, none in the gap
        state = world.state()
        assert all(f.in_contact for f in state.feet)
        balls = np.array([f.foot_position_m for f in state.feet])
        assert not in_gap(terrain, balls, RADIUS_M).any()
