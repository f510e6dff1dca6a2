"""Terrain-aware swing clearance: a swing never cuts through terrain the gait's map shows.

The kinematic stand-in robot of test_gait (no physics) walks on flat ground while the gait's
map (`height_fn`) holds a planted 12 cm wall across the path; every sample of every swing
that moves horizontally must keep the ball's bottom `swing_clearance_m` above the wall
wherever the ball is over it. Without the map the fixed 10 cm apex cuts through the wall.
"""

from __future__ import annotations

import math

import numpy as np

from foothold_sim.gait import CrawlGait, GaitConfig, Phase
from foothold_testing.kinematic_robot import DT_S, KinematicRobot

WALL_HEIGHT_M = 0.12
WALL_X_M = (0.29, 0.33)  # across the front feet's first strides


def wall_height(x, y):
    """The planted map: a 12 cm wall 4 cm thick across +y, flat elsewhere."""
    x = np.asarray(x, dtype=np.float64)
    inside = (x >= WALL_X_M[0]) & (x <= WALL_X_M[1])
    out = np.where(inside, WALL_HEIGHT_M, 0.0) + 0.0 * np.asarray(y, dtype=np.float64)
    return float(out) if out.ndim == 0 else out


def _over_wall(x: float, radius: float) -> bool:
    """The ball's footprint overlaps the wall."""
    return WALL_X_M[0] - radius < x < WALL_X_M[1] + radius


def swing_samples(gait: CrawlGait, seconds: float) -> list[tuple[np.ndarray, dict]]:
    """(swing foot ball centre, swing plan) at every tick that moves the foot horizontally."""
    robot = KinematicRobot(gait)
    gait.reset(robot.observe())
    gait.set_command(0.15)
    samples = []
    for _ in range(round(seconds / DT_S)):
        robot.tick()
        if gait.phase is Phase.SWING and gait._swing is not None:
            plan = gait._swing
            foot = robot.feet[plan['leg']].copy()
            start, target = np.array(plan['start'][:2]), np.array(plan['target'][:2])
            if min(np.hypot(*(foot[:2] - start)), np.hypot(*(foot[:2] - target))) > 1e-3:
                samples.append((foot, plan))
    return samples


def lowest_clearance_over_wall(gait: CrawlGait, seconds: float = 8.0) -> float:
    """Lowest height of the ball's bottom above the wall top while the ball is over it."""
    radius = gait.robot.foot_radius_m
    over = [
        foot[2] - radius - WALL_HEIGHT_M
        for foot, _ in swing_samples(gait, seconds)
        if _over_wall(foot[0], radius)
    ]
    assert over, 'no swing crossed the wall: the test terrain misses the feet'
    return min(over)


def test_swings_clear_a_planted_wall_by_the_margin():
    config = GaitConfig()
    gait = CrawlGait(config, height_fn=wall_height)
    clearance = lowest_clearance_over_wall(gait)
    # The path is checked at 24 samples and the map at 1 cm: allow 2 mm of sampling slack.
    assert clearance >= config.swing_clearance_m - 0.002


def test_without_the_map_the_fixed_apex_cuts_through_the_wall():
    gait = CrawlGait(GaitConfig(), height_fn=None)
    assert lowest_clearance_over_wall(gait) < 0.0


def test_clearance_off_keeps_the_fixed_apex():
    gait = CrawlGait(GaitConfig(swing_clearance_m=0.0), height_fn=wall_height)
    assert lowest_clearance_over_wall(gait) < 0.0


def test_flat_map_leaves_every_apex_as_before():
    """Where the map does not rise above the fixed apex, no swing changes (bit for bit)."""
    flat = CrawlGait(GaitConfig(), height_fn=lambda x, y: 0.0 * np.asarray(x, dtype=float))
    fixed = CrawlGait(GaitConfig(swing_clearance_m=0.0), height_fn=flat.height_fn)
    a = [(f.tolist(), p['apex']) for f, p in swing_samples(flat, 6.0)]
    b = [(f.tolist(), p['apex']) for f, p in swing_samples(fixed, 6.0)]
    assert a and a == b
    assert all(math.isfinite(apex) for _, apex in a)
