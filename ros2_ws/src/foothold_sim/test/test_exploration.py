"""Exploration: seeded grid candidates that pass the selector's filters; radius 0 changes
nothing; the swing-target log leaves the crawl bit for bit as it was."""

from __future__ import annotations

import numpy as np
import pytest

from foothold_sim.errors import GaitError
from foothold_sim.exploration import (
    MAX_EXPLORE_RADIUS_M,
    ExploreAround,
    Explorer,
    TargetLog,
    explore_radius_problem,
    run_seed,
)
from foothold_sim.foothold_selection import FootholdSelector, SelectionConfig, SwingContext
from foothold_sim.robot_description import FOOT_IDS
from foothold_sim.terrain import TerrainConfig, generate_terrain
from foothold_sim.world import PhysicsConfig, SimWorld

WALK_STEPS = 3200  # 8 s at 2.5 ms: a few swings after the settle


def rf_context() -> SwingContext:
    feet = np.array([[0.28, 0.20], [0.28, -0.20], [-0.28, 0.20], [-0.28, -0.20]])
    return SwingContext(
        leg=FOOT_IDS.index('RF'),
        nominal_xy=np.array([0.36, -0.20]),
        heading_rad=0.0,
        feet_xy=feet,
        stance_point_xy=np.array([0.24, -0.20]),  # 12 cm behind: reach cuts the front
        next_legs=(FOOT_IDS.index('LH'), FOOT_IDS.index('LF')),
    )


def test_explorer_picks_only_filtered_grid_candidates_within_its_radius() -> None:
    context = rf_context()
    explorer = Explorer(0.06, seed=5)
    reference = FootholdSelector(lambda *a: None, SelectionConfig(radius_m=0.06))
    points, keep = reference.filtered(context)
    allowed = {tuple(np.round(p, 9)) for p in points[keep]}
    assert 3 < len(allowed) < len(points)  # the filters drop some candidates here
    chosen = [explorer(context) for _ in range(300)]
    picked = {tuple(np.round(c, 9)) for c in chosen}
    assert picked <= allowed
    assert len(picked) > 0.8 * len(allowed)  # spread over the allowed candidates
    assert max(np.hypot(*(c - context.nominal_xy)) for c in chosen) <= 0.06 + 1e-9


def test_exploring_around_a_planner_draws_near_its_choice_and_alone_near_nominal() -> None:
    context = rf_context()
    planned = context.nominal_xy + np.array([-0.05, 0.02])  # the planner moved the foot
    around = ExploreAround(lambda ctx: planned, Explorer(0.04, seed=3))
    reference = FootholdSelector(lambda *a: None, SelectionConfig(radius_m=0.04))
    shifted = SwingContext(**{**vars(context), 'nominal_xy': planned})
    points, keep = reference.filtered(shifted)
    allowed = {tuple(np.round(p, 9)) for p in points[keep]}
    chosen = [around(context) for _ in range(200)]
    assert {tuple(np.round(c, 9)) for c in chosen} <= allowed
    assert max(np.hypot(*(c - planned)) for c in chosen) <= 0.04 + 1e-9
    assert max(np.hypot(*(c - context.nominal_xy)) for c in chosen) > 0.04  # not nominal's
    alone, plain = ExploreAround(None, Explorer(0.04, seed=3)), Explorer(0.04, seed=3)
    assert all(np.array_equal(alone(context), plain(context)) for _ in range(20))


def test_explorer_is_reproducible_per_seed_and_reseeds_per_run() -> None:
    context = rf_context()
    a, b, c = Explorer(0.04, seed=1), Explorer(0.04, seed=1), Explorer(0.04, seed=2)
    first = [a(context) for _ in range(20)]
    assert all(np.array_equal(x, b(context)) for x in first)
    assert not all(np.array_equal(x, c(context)) for x in first)
    a.reseed(1)
    assert all(np.array_equal(x, a(context)) for x in first)
    assert run_seed(7, 1.0, 0.5, 3.0) == run_seed(7, 1.0, 0.5, 3.0)
    assert run_seed(7, 1.0, 0.5, 3.0) != run_seed(7, 1.0, 0.5, 3.1)
    assert run_seed(7, 1.0, 0.5, 3.0) != run_seed(8, 1.0, 0.5, 3.0)


def test_a_radius_beyond_the_selectors_reach_is_refused_naming_the_limit() -> None:
    assert SelectionConfig().reach_m == MAX_EXPLORE_RADIUS_M
    assert explore_radius_problem(0.0) is None
    assert explore_radius_problem(MAX_EXPLORE_RADIUS_M) is None
    problem = explore_radius_problem(0.2)
    assert problem is not None and f'{MAX_EXPLORE_RADIUS_M} m' in problem and 'reach' in problem
    assert 'must be a number >= 0' in explore_radius_problem(-0.01)
    assert 'must be a number >= 0' in explore_radius_problem(float('nan'))
    with pytest.raises(GaitError, match='reach'):
        Explorer(0.16)


def _walk(selector) -> np.ndarray:
    """Trunk and foot x of an 8 s walk on a small rough terrain with `selector`."""
    terrain = generate_terrain(TerrainConfig(size_px=257), seed=3)
    with SimWorld(terrain, PhysicsConfig(window_size_px=129)) as world:
        world.gait.foothold_selector = selector
        world.reset_robot(-0.3, 0.0, 0.0)
        world.set_command(0.15)
        trace = []
        for _ in range(WALK_STEPS // 20):
            world.step(20)
            state = world.state()
            trace.append([*state.base_position_m, *(f.foot_position_m[0] for f in state.feet)])
        return np.array(trace)


def test_the_target_log_and_radius_0_leave_the_crawl_bit_identical_and_exploring_moves_it():
    plain = _walk(None)
    log = TargetLog()
    logged = _walk(log)
    assert np.array_equal(plain, logged)  # bit for bit: the default (radius 0) path
    targets = log.drain()
    assert len(targets) >= 4
    assert all(t.nominal_xy == t.commanded_xy for t in targets)
    explored_log = TargetLog(Explorer(0.06, seed=11))
    explored = _walk(explored_log)
    moved = explored_log.drain()
    assert any(t.nominal_xy != t.commanded_xy for t in moved)
    assert not np.array_equal(plain, explored)
