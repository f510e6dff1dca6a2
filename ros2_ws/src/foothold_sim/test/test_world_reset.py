"""A reset gives the same run whatever the world ran before (reproducible campaigns)."""

from __future__ import annotations

import numpy as np
import pytest

from foothold_sim.terrain import TerrainConfig, generate_terrain
from foothold_sim.world import PhysicsConfig, SimWorld

STEPS = 1200  # 3 s of walking: enough for the old history effect (~1e-6 m) to show
FIRST, SECOND = (1.0, 1.0, -2.36), (-1.2, 0.8, -0.6)


@pytest.fixture(scope='module')
def terrain():
    return generate_terrain(TerrainConfig(size_px=513), seed=11)


def walk(world: SimWorld, pose: tuple[float, float, float]) -> np.ndarray:
    """Reset to `pose`, walk, and return the trunk and feet positions."""
    world.reset_robot(*pose)
    world.set_command(0.15, 0.0)
    world.step(STEPS)
    state = world.state()
    return np.array([state.base_position_m, *(f.contact_position_m for f in state.feet)])


@pytest.mark.slow
def test_a_run_after_another_equals_the_same_run_in_a_fresh_world(terrain):
    with SimWorld(terrain, PhysicsConfig()) as fresh:
        alone = walk(fresh, SECOND)
    with SimWorld(terrain, PhysicsConfig()) as world:
        walk(world, FIRST)
        after = walk(world, SECOND)
    # Bit-identical. Before reset_robot reloaded a walked body, the same comparison differed
    # by 4.3e-6 m (Bullet's contact-pair bookkeeping survived the teleport).
    np.testing.assert_array_equal(after, alone)
