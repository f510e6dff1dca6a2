"""The family crawl (foothold_sim.gait.family_gait) down a planted 12 cm stair, real PyBullet:
every foot sent onto the lower step lands where it was sent and no stance foot slides during
the trunk shifts (3 cm each), where the slope posture alone leaves a hind leg straight above
the step."""

from __future__ import annotations

import dataclasses

import numpy as np
import pybullet
import pytest

from foothold_sim.gait import (
    FAMILY_GAIT_CHANGES,
    CrawlGait,
    GaitConfig,
    Phase,
    family_gait,
)
from foothold_sim.posture import SlopePosture, hip_rise
from foothold_sim.robot_description import FOOT_IDS
from foothold_sim.terrain import Terrain
from foothold_sim.world import SimWorld

STEP_M = 0.12  # the top rung of the stairs ladder (foothold_sim.terrain_families.LADDER_M)
STEP_X_M = 0.2  # the riser: upper step for x < this, lower step beyond
SIZE_PX = 301  # 3 m at 1 cm
START_X_M = -0.35
WALK_SPEED_MPS = 0.08
WALK_S = 16.0  # the trunk passes the riser and all four feet reach the lower step
TOUCHDOWN_TOLERANCE_M = 0.03  # a landed ball centre within this of its target (3D)
SHIFT_SLIDE_LIMIT_M = 0.03  # a stance ball's horizontal travel during one shift


def stair_terrain() -> Terrain:
    """Flat upper step (x < STEP_X_M) and a flat lower step STEP_M below, riser across y."""
    x = (np.arange(SIZE_PX) - (SIZE_PX - 1) / 2) * 0.01
    row = np.where(x < STEP_X_M, STEP_M, 0.0)
    return Terrain('stair', np.tile(row, (SIZE_PX, 1)).astype(np.float32), 0.01)


def walk_down(config: GaitConfig) -> dict:
    """Walk down the stair; per swing onto the lower step its landing error, per shift the
    largest horizontal slide of a stance ball, and whether the trunk stayed upright."""
    terrain = stair_terrain()
    landings, slides = [], []
    with SimWorld(terrain, gait_config=config) as world:
        world.reset_robot(START_X_M, 0.0, 0.0)
        gait = world.gait
        world.step(400)
        world.set_command(WALK_SPEED_MPS, 0.0)
        swing, shift_start, upright = None, None, True
        end_s = world.time_s + WALK_S
        while world.time_s < end_s:
            world.step(2)
            state = world.state()
            feet = np.array([f.foot_position_m for f in state.feet])
            if gait._swing is not None and swing is None:
                swing = dict(gait._swing)
            if gait._swing is None and swing is not None:
                target = np.array(swing['target'])
                if target[2] < STEP_M / 2:  # sent onto the lower step
                    landings.append(float(np.linalg.norm(feet[swing['leg']] - target)))
                swing = None
            if gait.phase is Phase.SHIFT and shift_start is None:
                shift_start = feet
            if gait.phase is not Phase.SHIFT and shift_start is not None:
                slides.append(float(np.max(np.linalg.norm((feet - shift_start)[:, :2], axis=1))))
                shift_start = None
            roll_pitch = pybullet.getEulerFromQuaternion(state.base_orientation_xyzw)[:2]
            if np.degrees(np.abs(roll_pitch)).max() > 30.0:
                upright = False
                break
        feet_low = [f.foot_position_m[2] < STEP_M / 2 for f in world.state().feet]
    return {'landings': landings, 'slides': slides, 'upright': upright, 'feet_low': feet_low}


@pytest.fixture(scope='module')
def family_walk() -> dict:
    return walk_down(family_gait())


def test_every_foot_sent_down_the_stair_lands_on_its_target(family_walk):
    # All four legs step down, each within 3 cm of where the gait sent it (no leg out of reach;
    # measured: at most 1.8 cm, against 4 to 10 cm with the slope posture alone).
    assert family_walk['upright']
    assert all(family_walk['feet_low']), family_walk['feet_low']
    assert len(family_walk['landings']) >= len(FOOT_IDS)
    assert max(family_walk['landings']) < TOUCHDOWN_TOLERANCE_M, family_walk['landings']


def test_no_stance_foot_slides_during_the_trunk_shifts_down_the_stair(family_walk):
    assert len(family_walk['slides']) >= 8
    assert max(family_walk['slides']) < SHIFT_SLIDE_LIMIT_M, family_walk['slides']


def test_without_the_family_changes_a_leg_sent_down_the_stair_does_not_get_there():
    # The slope posture alone fits the plane of the three stance feet on the upper step: the
    # hind hip stays 0.34 m above that step, 0.46 m above the lower one, out of the 0.42 m
    # leg's reach. The foot stops short of its target, and what follows slides or falls.
    walk = walk_down(dataclasses.replace(GaitConfig(), posture='slope'))
    missed = [d for d in walk['landings'] if d >= TOUCHDOWN_TOLERANCE_M]
    assert missed or not walk['upright'], walk


def test_the_family_changes_are_off_in_the_default_gait():
    default, family = GaitConfig(), family_gait()
    assert not default.posture_anticipates_foothold and default.max_hip_height_m == 0.0
    for name, value in FAMILY_GAIT_CHANGES.items():
        assert getattr(family, name) == value
    undone = {name: getattr(default, name) for name in FAMILY_GAIT_CHANGES}
    assert dataclasses.replace(family, **undone) == default  # nothing else changes


def test_the_reach_cap_keeps_every_fitted_hip_within_reach_of_its_foot():
    # Feet on three stairs 12 cm apart: the least-squares plane puts the lowest foot's hip
    # several cm above the standing height; the cap holds every hip at most 3 cm above it.
    hips = CrawlGait().kin.hips
    feet = [[0.3, 0.2, 0.24], [0.3, -0.2, 0.24], [-0.2, 0.2, 0.0], [-0.2, -0.2, 0.12]]
    excess = {}
    for name, cap in (('free', None), ('capped', 0.03)):
        posture = SlopePosture(hips, 0.3, 0.3, max_hip_excess_m=cap)
        posture.reset(feet, 0.0)
        for _ in range(400):  # 2 s at 200 Hz: the filters settle
            rotation = posture.update(feet, [True] * 4, 0.005, 0.0)
        excess[name] = max(
            posture.height_ref_m + hip_rise(rotation, hips[leg]) - feet[leg][2] for leg in range(4)
        )
    assert excess['free'] > 0.035
    assert excess['capped'] <= 0.03 + 1e-9


def test_anticipation_fits_the_coming_foothold_without_moving_the_standing_cap():
    # A shift before a hind leg steps 12 cm down: the fit takes the coming foothold, so the
    # trunk lowers; the cap still holds for the feet that stand, so it does not lower further.
    hips = CrawlGait().kin.hips
    feet = [[0.3, 0.2, 0.12], [0.3, -0.2, 0.12], [-0.2, 0.2, 0.12], [-0.2, -0.2, 0.12]]
    plain = SlopePosture(hips, 0.3, 0.3, max_hip_excess_m=0.03)
    coming = SlopePosture(hips, 0.3, 0.3, max_hip_excess_m=0.03)
    for posture in (plain, coming):
        posture.reset(feet, 0.0)
    for _ in range(200):
        plain.update(feet, [True] * 4, 0.005, 0.0)
        coming.update(feet, [True] * 4, 0.005, 0.0, coming=(2, [-0.1, 0.2, 0.0]))
    assert plain.height_ref_m == pytest.approx(0.12, abs=1e-6)
    assert 0.12 - 0.06 < coming.height_ref_m < 0.12 - 0.015
    assert coming.gradient[0] > 0.05  # nose up: the hind end lowers towards the lower step
