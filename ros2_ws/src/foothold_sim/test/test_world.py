"""SimWorld: the ground equals the terrain image (ray tests), standing, contacts, health."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import pytest

from foothold_sim.errors import SimulationError
from foothold_sim.kinematics import LegKinematics
from foothold_sim.robot_description import FOOT_IDS, JOINT_NAMES
from foothold_sim.state import HealthStatus
from foothold_sim.terrain import (
    Terrain,
    TerrainConfig,
    generate_terrain,
    load_terrain,
    save_terrain,
)
from foothold_sim.world import PhysicsConfig, SimWorld

RAY_POINTS = 3000
TRIANGLE_TOLERANCE_M = 2e-5  # float32 heights and PyBullet's ray arithmetic


@pytest.fixture(scope='module')
def rough_world():
    terrain = generate_terrain(TerrainConfig(size_px=513), seed=21)
    with SimWorld(terrain, PhysicsConfig(window_size_px=257)) as world:
        yield world


def triangulated_height(terrain: Terrain, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Height of PyBullet's heightfield surface: each cell split along the diagonal from
    (row, col + 1) to (row + 1, col) (found by probing a single raised pixel)."""
    row, col = terrain.world_to_pixel(x, y)
    r0, c0 = np.floor(row).astype(int), np.floor(col).astype(int)
    v, u = row - r0, col - c0
    h = terrain.heights_m.astype(np.float64)
    h00, h01 = h[r0, c0], h[r0, c0 + 1]
    h10, h11 = h[r0 + 1, c0], h[r0 + 1, c0 + 1]
    lower = h00 + u * (h01 - h00) + v * (h10 - h00)
    upper = h11 + (1 - u) * (h10 - h11) + (1 - v) * (h01 - h11)
    return np.where(u + v <= 1.0, lower, upper)


def window_points(world: SimWorld, rng: np.random.Generator) -> np.ndarray:
    """Random points inside the current window, away from its two pinned corner pixels."""
    ground, res = world.ground, world.terrain.resolution_m
    cx, cy = ground.centre_m
    half = ((ground.cols - 1) / 2.0 - 3.0) * res
    return np.column_stack(
        (
            rng.uniform(cx - half, cx + half, RAY_POINTS),
            rng.uniform(cy - half, cy + half, RAY_POINTS),
        )
    )


def assert_ground_matches_image(world: SimWorld, rng: np.random.Generator) -> None:
    points = window_points(world, rng)
    rays = world.ground.ray_heights(points)
    assert not np.any(np.isnan(rays)), 'rays missed the ground inside the window'
    exact = triangulated_height(world.terrain, points[:, 0], points[:, 1])
    assert np.max(np.abs(rays - exact)) < TRIANGLE_TOLERANCE_M
    bilinear = world.terrain.height_at(points[:, 0], points[:, 1])
    assert np.mean(np.abs(rays - bilinear) < 1e-3) > 0.97  # differ only across step edges


def test_rays_hit_the_terrain_image(rough_world):
    assert_ground_matches_image(rough_world, np.random.default_rng(0))


def test_rays_hit_the_terrain_image_after_a_window_move(rough_world):
    assert rough_world.ground.move_to(1.1, -0.9)
    assert rough_world.ground.centre_m == pytest.approx((1.1, -0.9), abs=0.006)
    assert_ground_matches_image(rough_world, np.random.default_rng(1))
    outside = rough_world.ground.ray_heights(np.array([[-1.5, 1.5]]))
    assert np.isnan(outside[0])  # the old place is gone: one window, not a growing terrain
    rough_world.ground.move_to(0.0, 0.0)


@pytest.mark.slow
def test_full_size_terrain_file_loads_into_a_correct_ground(tmp_path):
    terrain = generate_terrain(TerrainConfig(), seed=2)
    loaded = load_terrain(save_terrain(terrain, tmp_path))
    assert loaded.shape_px == (2049, 2049)
    with SimWorld(loaded) as world:
        world.reset_robot(7.5, -6.0, 0.3)
        assert world.ground.centre_m == pytest.approx((7.5, -6.0), abs=0.006)
        assert_ground_matches_image(world, np.random.default_rng(2))


@pytest.mark.slow
def test_robot_stands_on_flat_ground_carrying_its_weight():
    with SimWorld(Terrain.flat(257)) as world:
        world.step(800)
        state = world.state()
        assert world.health() == (True, '')
        assert all(foot.in_contact for foot in state.feet)
        total = np.sum([foot.contact_force_n for foot in state.feet], axis=0)
        weight = world.robot.total_mass_kg * world.config.gravity_mps2
        assert total == pytest.approx([0.0, 0.0, weight], abs=0.03 * weight)
        expected_z = world.robot.foot_radius_m + world.gait.config.standing_height_m
        assert state.base_position_m[2] == pytest.approx(expected_z, abs=0.01)
        for foot in state.feet:
            assert foot.contact_position_m[2] == pytest.approx(0.0, abs=1e-3)


@pytest.mark.slow
def test_friction_holds_the_robot_on_a_slope():
    slope = math.tan(math.radians(10.0))
    x = (np.arange(257) - 128) * 0.01
    heights = np.tile((slope * x).astype(np.float32), (257, 1))
    with SimWorld(Terrain('ramp', heights, 0.01)) as world:
        world.step(400)
        start = np.array(world.state().base_position_m)
        world.step(400)
        state = world.state()
        assert np.linalg.norm(np.array(state.base_position_m) - start) < 0.005
        total = np.sum([foot.contact_force_n for foot in state.feet], axis=0)
        weight = world.robot.total_mass_kg * world.config.gravity_mps2
        # Friction points up the slope: the contact forces add up to a vertical weight.
        assert total == pytest.approx([0.0, 0.0, weight], abs=0.03 * weight)


def test_state_layout_and_forward_kinematics(rough_world):
    rough_world.reset_robot(0.2, 0.1, 1.0)
    rough_world.step(200)
    state = rough_world.state()
    assert state.joint_names == JOINT_NAMES and len(state.joint_positions_rad) == 12
    assert [foot.foot_id for foot in state.feet] == list(FOOT_IDS)
    assert np.linalg.norm(state.base_orientation_xyzw) == pytest.approx(1.0)
    rot = np.array(pybullet.getMatrixFromQuaternion(state.base_orientation_xyzw)).reshape(3, 3)
    q = np.array(state.joint_positions_rad).reshape(4, 3)
    feet = np.array(state.base_position_m) + LegKinematics(rough_world.robot).forward(q) @ rot.T
    links = pybullet.getLinkStates(
        rough_world.robot_id, rough_world.foot_links, physicsClientId=rough_world.client
    )
    assert np.allclose(feet, [link[0] for link in links], atol=1e-6)
    assert state.foot('RH').foot_id == 'RH'


def test_state_and_health_equals_state_and_health_status(rough_world):
    rough_world.reset_robot(0.0, 0.0, 0.3)
    rough_world.set_command(0.05)
    rough_world.step(300)
    assert rough_world.state_and_health() == (rough_world.state(), *rough_world.health_status())
    rough_world.set_command(0.0)


def test_window_move_under_a_standing_robot_keeps_the_feet_still(rough_world):
    rough_world.reset_robot(0.3, 0.0, 0.0)
    rough_world.step(400)
    before = np.array([f.contact_position_m for f in rough_world.state().feet])
    for dx in (0.1, 0.25, -0.2, 0.0):
        assert rough_world.ground.move_to(0.3 + dx, dx)
        rough_world.step(40)
    after = np.array([f.contact_position_m for f in rough_world.state().feet])
    assert np.max(np.linalg.norm(after - before, axis=1)) < 0.002
    assert rough_world.health()[0]


def test_placement_outside_the_terrain_is_refused(rough_world):
    with pytest.raises(SimulationError, match='must be at least 0.5 m inside'):
        rough_world.reset_robot(2.5, 0.0, 0.0)


def test_health_detects_falling_through_and_explosions():
    with SimWorld(Terrain.flat(129)) as world:
        assert world.health_status() == (HealthStatus.OK, '')
        cid, rid = world.client, world.robot_id
        pybullet.resetBaseVelocity(rid, [60.0, 0.0, 0.0], [0.0] * 3, physicsClientId=cid)
        status, reason = world.health_status()
        assert status is HealthStatus.EXPLODED and 'trunk speed 60.0 m/s' in reason
        pybullet.resetBaseVelocity(rid, [math.nan, 0.0, 0.0], [0.0] * 3, physicsClientId=cid)
        assert world.health() == (False, 'NaN or inf in the trunk or joint state')
        world.reset_robot(0.0, 0.0, 0.0)
        pybullet.resetBasePositionAndOrientation(
            rid, [0.0, 0.0, -0.3], [0, 0, 0, 1], physicsClientId=cid
        )
        status, reason = world.health_status()
        assert status is HealthStatus.BELOW_TERRAIN and 'below the terrain surface' in reason
        assert world.state_and_health()[1:] == (status, reason)


def test_rays_hit_a_sloped_terrain_after_a_window_move():
    """A 20 deg slope spans metres of height: the pinned window must still show it exactly."""
    terrain = generate_terrain(
        TerrainConfig(size_px=513, slope_deg=20.0, step_height_m=0.09), seed=22
    )
    with SimWorld(terrain, PhysicsConfig(window_size_px=257)) as world:
        world.reset_robot(1.2, -0.8, 0.0)
        assert world.ground.centre_m == pytest.approx((1.2, -0.8), abs=0.006)
        assert_ground_matches_image(world, np.random.default_rng(3))


@pytest.mark.parametrize('family', ['stones', 'gaps', 'stairs'])
def test_rays_hit_family_terrains_floor_and_tops(family):
    """12 cm gaps and 36 cm stairs: the simulator's ground is the image, floors included."""
    from foothold_sim.terrain_families import make_family

    terrain = generate_terrain(TerrainConfig(size_px=401), 5, family=make_family(family, 6))
    with SimWorld(terrain, PhysicsConfig(window_size_px=257)) as world:
        assert_ground_matches_image(world, np.random.default_rng(4))
        points = window_points(world, np.random.default_rng(5))
        rays = world.ground.ray_heights(points)
        assert rays.min() < 0.005 and rays.max() > 0.115  # both the floors and the tops
