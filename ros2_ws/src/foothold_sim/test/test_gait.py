"""Crawl gait on a kinematic stand-in robot (no physics): order, support margin, progress."""

from __future__ import annotations

import math

import numpy as np
import pytest

from foothold_sim.errors import GaitError
from foothold_sim.gait import CrawlGait, GaitConfig, Phase
from foothold_sim.geometry import (
    closest_point_in_triangle,
    shrink_triangle,
    support_forces,
)
from foothold_sim.kinematics import LegKinematics
from foothold_sim.robot_description import FOOT_IDS, RobotParams
from foothold_testing.kinematic_robot import DT_S, KinematicRobot


def run(gait: CrawlGait, seconds: float, ground: bool = True):
    robot = KinematicRobot(gait, ground)
    gait.reset(robot.observe())
    swings, margins = [], []
    for _ in range(int(seconds / DT_S)):
        robot.tick()
        leg = gait.swing_leg
        if leg is not None:
            if not swings or swings[-1] != leg:
                swings.append(leg)
            stance = [i for i, f in enumerate(FOOT_IDS) if f != leg]
            margins.append(_inside_margin(gait.body_target_m[:2], robot.feet[stance, :2]))
    return robot, swings, margins


def _inside_margin(point, tri):
    """Signed distance of `point` inside triangle `tri` (negative outside)."""
    dists = []
    for i in range(3):
        a, b, c = tri[i], tri[(i + 1) % 3], tri[(i + 2) % 3]
        edge = b - a
        normal = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
        if normal @ (c - a) < 0:
            normal = -normal
        dists.append(float(normal @ (point - a)))
    return min(dists)


def test_swing_order_is_the_thesis_order():
    gait = CrawlGait()
    gait.set_command(0.04)
    _, swings, _ = run(gait, 12.0)
    assert swings[:8] == ['RF', 'LH', 'LF', 'RH'] * 2


@pytest.mark.slow
def test_com_stays_inside_support_triangle_with_margin_during_swings():
    gait = CrawlGait()
    gait.set_command(0.04)
    _, _, margins = run(gait, 15.0)
    assert min(margins) >= gait.config.support_margin_m - 1e-6


@pytest.mark.slow
def test_walks_forward_at_the_commanded_speed():
    gait = CrawlGait()
    gait.set_command(0.04)
    robot, _, _ = run(gait, 30.0)
    assert robot.base[0] == pytest.approx(0.04 * 30.0, rel=0.25)
    assert abs(robot.base[1]) < 0.05


def test_speed_is_limited_by_the_stride():
    gait = CrawlGait()
    gait.set_command(5.0)
    c = gait.config
    assert gait.speed_mps == pytest.approx(
        min(c.max_speed_mps, c.max_stride_m / c.cycle_duration_s)
    )


@pytest.mark.slow
def test_yaw_rate_turns_the_heading():
    gait = CrawlGait()
    gait.set_command(0.03, yaw_rate_radps=0.05)
    run(gait, 20.0)
    assert gait.yaw_target_rad == pytest.approx(1.0, abs=0.2)


def test_touchdown_timeout_when_the_ground_is_missing():
    gait = CrawlGait()
    gait.set_command(0.04)
    _, swings, _ = run(gait, 6.0, ground=False)
    assert gait.touchdown_timeouts >= 2
    assert swings[:2] == ['RF', 'LH']  # the gait goes on after a timeout


def test_zero_command_stands_still():
    gait = CrawlGait()
    robot, swings, _ = run(gait, 3.0)
    assert swings == [] and gait.phase is Phase.STAND
    assert np.allclose(robot.base[:2], 0.0, atol=1e-6)


def test_non_finite_command_is_refused():
    with pytest.raises(GaitError, match='finite'):
        CrawlGait().set_command(math.nan)


def test_bad_foot_order_is_refused():
    with pytest.raises(GaitError, match='must list each of'):
        CrawlGait(GaitConfig(foot_order=('RF', 'RF', 'LF', 'RH')))


def test_swing_apex_clears_the_terrain_height():
    gait = CrawlGait()
    gait.set_command(0.04)
    robot = KinematicRobot(gait)
    gait.reset(robot.observe())
    apex = 0.0
    for _ in range(int(3.0 / DT_S)):
        robot.tick()
        if gait.swing_leg == 'RF':
            apex = max(apex, robot.feet[1, 2])
    assert apex >= robot.radius + gait.config.swing_apex_m - 0.01


def test_geometry_helpers():
    tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    small = shrink_triangle(tri, 0.1)
    assert _inside_margin(small[0], tri) == pytest.approx(0.1)
    assert np.allclose(closest_point_in_triangle(np.array([2.0, 2.0]), tri), [0.5, 0.5])
    assert np.allclose(closest_point_in_triangle(np.array([0.2, 0.2]), tri), [0.2, 0.2])
    forces = support_forces(tri, np.array([0.25, 0.25]), 100.0)
    assert forces.sum() == pytest.approx(100.0)
    assert forces @ tri == pytest.approx([25.0, 25.0])  # zero moment about the CoM


def test_leg_kinematics_round_trip_and_jacobian():
    kin = LegKinematics(RobotParams())
    rng = np.random.default_rng(0)
    q = rng.uniform(kin.q_lower * 0.7, kin.q_upper * 0.7)
    q[:, 2] = kin.knee_signs * rng.uniform(0.3, 2.0, 4)
    assert np.allclose(kin.inverse(kin.forward(q)), q, atol=1e-9)
    jac = kin.jacobian(q)
    for j in range(3):
        dq = np.zeros_like(q)
        dq[:, j] = 1e-6
        numeric = (kin.forward(q + dq) - kin.forward(q - dq)) / 2e-6
        assert np.allclose(jac[:, :, j], numeric, atol=1e-6)
