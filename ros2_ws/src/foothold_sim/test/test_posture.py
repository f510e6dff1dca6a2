"""Slope posture geometry (foothold_sim.posture) and the gait's posture option, no physics."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import pytest

from foothold_sim.errors import GaitError
from foothold_sim.gait import CrawlGait, GaitConfig, GaitObservation
from foothold_sim.geometry import rot_z
from foothold_sim.posture import (
    MAX_TILT_DEG,
    SlopePosture,
    attitude,
    clip_gradient,
    fit_plane,
    rotation_zyx,
)

SLOPE_DEG = 15.0
CROSS_SLOPE_DEG = 5.0


def _plane_z(x: float, y: float) -> float:
    return math.tan(math.radians(SLOPE_DEG)) * x + math.tan(math.radians(CROSS_SLOPE_DEG)) * y


def test_plane_fit_recovers_a_tilted_plane_and_refuses_collinear_feet():
    points = [(x, y, _plane_z(x, y) + 0.2) for x, y in ((0.3, 0.2), (-0.2, 0.25), (0.1, -0.3))]
    x0, y0, gx, gy = fit_plane(points)
    assert gx == pytest.approx(math.tan(math.radians(SLOPE_DEG)))
    assert gy == pytest.approx(math.tan(math.radians(CROSS_SLOPE_DEG)))
    assert (x0, y0) == pytest.approx((0.2 / 3.0, 0.15 / 3.0))
    assert fit_plane([(0.0, 0.0, 0.0), (0.1, 0.1, 0.1), (0.2, 0.2, 0.0)]) is None
    assert fit_plane([(0.0, 0.0, 0.0), (0.1, 0.0, 0.1)]) is None


@pytest.mark.parametrize('yaw_deg', [0.0, 20.0, -110.0])
def test_attitude_puts_the_trunk_axes_in_the_plane(yaw_deg):
    gx, gy = math.tan(math.radians(SLOPE_DEG)), math.tan(math.radians(CROSS_SLOPE_DEG))
    yaw = math.radians(yaw_deg)
    rotation = np.array(rotation_zyx(*attitude(gx, gy, yaw), yaw))
    for axis in rotation[:, 0], rotation[:, 1]:  # trunk x and y in the world
        assert axis[2] == pytest.approx(gx * axis[0] + gy * axis[1])  # rises with the plane
    assert math.atan2(rotation[1, 0], rotation[0, 0]) == pytest.approx(yaw)  # heading kept
    assert np.allclose(rotation @ rotation.T, np.eye(3))


def test_rotation_follows_pybullets_euler_convention():
    roll, pitch, yaw = 0.1, -0.25, 0.7
    quat = pybullet.getQuaternionFromEuler([roll, pitch, yaw])
    expected = np.array(pybullet.getMatrixFromQuaternion(quat)).reshape(3, 3)
    assert np.allclose(rotation_zyx(roll, pitch, yaw), expected)


def test_uphill_walk_pitches_the_nose_up():
    _, pitch = attitude(math.tan(math.radians(SLOPE_DEG)), 0.0, 0.0)
    assert pitch == pytest.approx(-math.radians(SLOPE_DEG))
    _, pitch = attitude(math.tan(math.radians(SLOPE_DEG)), 0.0, math.pi)  # downhill
    assert pitch == pytest.approx(math.radians(SLOPE_DEG))


def test_tilt_is_clipped():
    gx, gy = clip_gradient(3.0, 4.0)
    assert math.degrees(math.atan(math.hypot(gx, gy))) == pytest.approx(MAX_TILT_DEG)
    assert gx / gy == pytest.approx(0.75)
    assert clip_gradient(0.1, 0.0) == (0.1, 0.0)


def _tilted_stand(gait: CrawlGait, yaw: float) -> GaitObservation:
    """Feet on the tilted plane under the nominal stance of a trunk at the origin."""
    feet = (rot_z(yaw) @ gait.nominal_feet_m.T).T
    feet[:, 2] = [_plane_z(x, y) for x, y in feet[:, :2]]
    base = np.array([0.0, 0.0, _plane_z(0.0, 0.0) + gait.config.standing_height_m])
    return GaitObservation(
        0.0, base, rot_z(yaw), gait.nominal_joint_positions(), feet, np.full(4, 50.0)
    )


def test_slope_posture_keeps_each_hip_the_standing_height_above_its_foot():
    yaw = math.radians(20.0)
    gait = CrawlGait(GaitConfig(posture='slope'))
    obs = _tilted_stand(gait, yaw)
    gait.update(obs)
    rotation, body = gait.rotation_target, gait.body_target_m
    hips = body + gait.kin.hips @ rotation.T
    vertical = hips[:, 2] - obs.foot_positions_m[:, 2]
    assert np.allclose(vertical, gait.config.standing_height_m, atol=0.01)
    legs = gait.kin.forward(gait.update(obs).q_des_rad)  # stance legs, trunk frame
    assert np.linalg.norm(legs - gait.kin.hips, axis=1).max() < 0.36  # flat-ground length
    level = CrawlGait()
    level.update(_tilted_stand(level, yaw))
    level_hips = level.body_target_m + level.kin.hips
    level_vertical = level_hips[:, 2] - obs.foot_positions_m[:, 2]
    assert level_vertical.max() > 0.39  # the hind legs nearly straight


def test_slope_posture_filters_towards_a_new_plane():
    posture = SlopePosture(np.zeros((4, 3)), tilt_tau_s=0.3, height_tau_s=0.3)
    flat = [[0.3, 0.2, 0.0], [0.3, -0.2, 0.0], [-0.3, 0.2, 0.0], [-0.3, -0.2, 0.0]]
    posture.reset(flat, 0.0)
    tilted = [[x, y, 0.2 * x] for x, y, _ in flat]
    posture.update(tilted, [True] * 4, 0.3, 0.0)
    assert posture.gradient[0] == pytest.approx(0.2 * (1.0 - math.exp(-1.0)))
    for _ in range(100):
        posture.update(tilted, [True, False, True, True], 0.05, 0.0)
    assert posture.gradient == pytest.approx((0.2, 0.0))


def test_default_posture_is_level_and_unknown_postures_are_refused():
    assert GaitConfig().posture == 'level'
    assert CrawlGait().posture is None
    with pytest.raises(GaitError, match="posture 'tilted' is not known; use one of level, slope"):
        CrawlGait(GaitConfig(posture='tilted'))
