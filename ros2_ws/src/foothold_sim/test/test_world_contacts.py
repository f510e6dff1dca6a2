"""SimWorld.state() foot contacts against numpy sums over PyBullet's raw contact points."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from foothold_sim.robot_description import FOOT_IDS
from foothold_sim.state import HealthStatus
from foothold_sim.terrain import TerrainConfig, generate_terrain
from foothold_sim.world import SimWorld

FOOT_SURFACE_TOLERANCE_M = 0.002  # penetration and the force-weighted mean of points


def numpy_contacts(world: SimWorld, link: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(force, force-weighted centre, torque about it, normal total) of one foot link."""
    points = [
        cp
        for cp in pybullet.getContactPoints(
            world.robot_id, world.ground.body_id, physicsClientId=world.client
        )
        if cp[3] == link
    ]
    if not points:
        return np.zeros(3), np.zeros(3), np.zeros(3), 0.0
    where = np.array([cp[6] for cp in points])
    forces = np.array(
        [
            cp[9] * np.array(cp[7]) + cp[10] * np.array(cp[11]) + cp[12] * np.array(cp[13])
            for cp in points
        ]
    )
    weights = np.maximum([cp[9] for cp in points], 0.0)
    total = float(weights.sum())
    centre = weights @ where / total if total > 0.0 else where.mean(axis=0)
    return forces.sum(axis=0), centre, np.cross(where - centre, forces).sum(axis=0), total


@pytest.mark.slow
def test_state_contacts_equal_numpy_sums_while_walking_on_rough_terrain():
    terrain = generate_terrain(TerrainConfig(size_px=513), seed=21)
    with SimWorld(terrain) as world:
        world.reset_robot(-0.5, 0.0, 0.0)
        world.set_command(0.05)
        threshold = world.config.contact_force_threshold_n
        swings = set()
        for _ in range(60):
            world.step(23)
            state = world.state()
            assert world.health_status() == (HealthStatus.OK, '')
            links = pybullet.getLinkStates(
                world.robot_id, world.foot_links, physicsClientId=world.client
            )
            for foot, link, link_state in zip(state.feet, world.foot_links, links):
                force, centre, torque, normal = numpy_contacts(world, link)
                assert foot.in_contact == (normal > threshold)
                assert foot.contact_force_n == pytest.approx(force, abs=1e-9)
                assert foot.contact_torque_nm == pytest.approx(torque, abs=1e-9)
                expected = centre if foot.in_contact else link_state[0]  # foot centre
                assert foot.contact_position_m == pytest.approx(expected, abs=1e-12)
                assert foot.foot_position_m == pytest.approx(link_state[0], abs=1e-12)
                if foot.in_contact:  # the contact point lies on the ball's surface
                    gap = np.linalg.norm(
                        np.subtract(foot.contact_position_m, foot.foot_position_m)
                    )
                    assert gap < world.robot.foot_radius_m + FOOT_SURFACE_TOLERANCE_M
            swings |= {f.foot_id for f in state.feet if not f.in_contact}
            assert max(map(abs, state.joint_torques_nm)) <= world.robot.joint_torque_limit_nm
        assert swings == set(FOOT_IDS)  # every foot was seen in the air and on the ground
