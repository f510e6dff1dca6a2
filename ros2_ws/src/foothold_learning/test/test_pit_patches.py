"""What every scorer sees of a gap deeper than the thesis's 6 cm: the patch normaliser rescales
linearly (never clips), the SVR features and the heuristic's pit term read the depth."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy import ndimage

from foothold_learning import contract
from foothold_learning.closed_loop import foothold_scorers
from foothold_learning.closed_loop.foothold_scorers import TerrainHeightSource, make_scorer
from foothold_learning.maps.cnn_fully_conv import score_map
from foothold_learning.models.cnn import FootholdCnn
from foothold_learning.models.model_configs import CnnConfig
from foothold_learning.models.svr_features import patch_features
from foothold_sim.robot_description import RobotParams
from foothold_sim.terrain import Terrain, TerrainConfig, generate_terrain
from foothold_sim.terrain_families import make_family

DEPTH_M = 0.12
SIZE_PX = 201  # 2 m at 1 cm


def _x_m() -> np.ndarray:
    return (np.arange(SIZE_PX) - (SIZE_PX - 1) / 2) * 0.01


def trench_terrain(width_m: float, depth_m: float = DEPTH_M, slope: float = 0.0) -> Terrain:
    """Ground at depth_m with one trench |x| < width/2 down to 0 (a planted gap), on a slope."""
    x = _x_m()
    row = np.where(np.abs(x) < width_m / 2 - 1e-9, 0.0, depth_m) + slope * x
    return Terrain('trench', np.repeat(row[None, :], SIZE_PX, axis=0) - row.min(), 0.01)


def pit_terrain(side_m: float) -> Terrain:
    """A square pit of side side_m, DEPTH_M deep, in flat ground (closed on four sides)."""
    x = _x_m()
    inside = (np.abs(x)[None, :] < side_m / 2) & (np.abs(x)[:, None] < side_m / 2)
    return Terrain('pit', np.where(inside, 0.0, DEPTH_M), 0.01)


def patches_at(terrain: Terrain, xy, heading: float = 0.0) -> contract.FootholdPatches:
    return TerrainHeightSource(terrain).patches(np.asarray(xy, dtype=np.float64), heading)


def test_normaliser_rescales_linearly_beyond_the_thesis_range():
    """A 12 cm gap reads 2 x the 6 cm scale: X = -0.5 below a stone, 1.5 above a pit floor."""
    terrain = trench_terrain(0.12)
    on_floor, on_ground = patches_at(terrain, [[0.0, 0.0], [0.10, 0.0]]).heightmap
    assert on_floor[10, 10] == 0.5 and on_floor.max() == pytest.approx(1.5)
    assert on_ground[10, 10] == 0.5 and on_ground.min() == pytest.approx(-0.5)
    flat = patches_at(Terrain.flat(SIZE_PX), [[0.0, 0.0]]).heightmap[0]
    assert np.all(flat == 0.5)
    assert np.abs(on_floor - flat).max() == pytest.approx(1.0)  # the pit is not flat ground
    # a 6 cm deep trench gives exactly half the contrast: depth is kept, not saturated
    shallow = patches_at(trench_terrain(0.12, 0.06), [[0.0, 0.0]]).heightmap[0]
    assert shallow.max() == pytest.approx(1.0)


def test_thesis_patches_stay_in_the_unit_range_and_equal_the_formula():
    """Thesis terrains (6 cm range) are untouched by the choice: X in [0, 1], same bits."""
    terrain = generate_terrain(TerrainConfig(size_px=257), seed=21)
    rng = np.random.default_rng(0)
    xy = rng.uniform(-1.0, 1.0, size=(500, 2))
    patches = patches_at(terrain, xy, heading=0.7)
    raw = patches.heightmap_raw_m.astype(np.float64)
    expected = (0.5 * (raw - raw[:, 10:11, 10:11]) / 0.06 + 0.5).astype(np.float32)
    assert np.array_equal(patches.heightmap, expected)
    assert patches.heightmap.min() >= 0.0 and patches.heightmap.max() <= 1.0


def test_svr_features_tell_a_pit_floor_from_flat_ground():
    terrain = trench_terrain(0.12)
    pit, flat = patch_features(patches_at(terrain, [[0.0, 0.0], [0.6, 0.0]]).heightmap_raw_m)
    assert np.allclose(flat, 0.0)
    assert pit[3] == pytest.approx(DEPTH_M, abs=1e-6)  # range_patch_m
    assert pit[4] == pytest.approx(DEPTH_M, abs=1e-6)  # max_minus_center_m


def test_cnn_score_maps_stay_exact_on_deep_gaps():
    """The linear normaliser keeps the fully-convolutional CNN map equal to the patch path
    (a clip would not commute with conv1)."""
    torch.manual_seed(3)
    model = FootholdCnn(CnnConfig(), slip_mean_m=0.01, slip_std_m=0.02)
    terrain = generate_terrain(TerrainConfig(size_px=161), 4, family=make_family('stones', 5))
    fast = score_map(model, terrain.heights_m)
    slow = score_map(model, terrain.heights_m, force_batched=True)
    valid = np.isfinite(slow)
    assert valid.sum() > 5000
    np.testing.assert_allclose(fast[valid], slow[valid], atol=1e-5)


@pytest.mark.parametrize('width_m', [0.06, 0.08, 0.12, 0.16])
def test_heuristic_reads_the_floor_of_a_gap_wider_than_the_ball_as_bad(width_m):
    scorer = make_scorer('heuristic', TerrainHeightSource(trench_terrain(width_m)))
    for heading in (0.0, 0.4, np.pi / 2):  # the trench along and across the walking direction
        slip, valid = scorer('LF', heading, np.array([[0.0, 0.0], [0.0, 0.3], [0.6, 0.2]]))
        assert valid.all()
        # the floor: a pit (its pixel walls slope over 1 cm, so the ball sits up to 1.4 cm high)
        assert slip[0] > 0.85 * DEPTH_M and slip[1] > 0.85 * DEPTH_M
        assert slip[2] < 1e-9  # solid ground far from the trench


def test_heuristic_pit_term_on_a_closed_pit_a_slope_and_a_single_step():
    pit = make_scorer('heuristic', TerrainHeightSource(pit_terrain(0.10)))
    slip, _ = pit('RH', 0.3, np.array([[0.0, 0.0], [0.02, -0.02]]))
    assert np.all(slip > 0.9 * DEPTH_M)
    # a trench on a 0.2 rise per metre slope: still a pit
    sloped = make_scorer('heuristic', TerrainHeightSource(trench_terrain(0.10, slope=0.2)))
    assert sloped('LF', 0.0, np.array([[0.0, 0.0]]))[0][0] > 0.8 * DEPTH_M
    # the foot of one step up (one side high only) is not a pit
    x = _x_m()
    row = np.where(x >= 0.04, DEPTH_M, 0.0)
    step = Terrain('step', np.repeat(row[None, :], SIZE_PX, axis=0), 0.01)
    pit_term = foothold_scorers.pit_depth_m(patches_at(step, [[-0.02, 0.0]]).heightmap_raw_m, 0.01)
    assert pit_term[0] == 0.0


def test_a_gap_narrower_than_the_ball_is_bridged_by_the_support():
    """The ball rests on both rims of a 2 cm gap: the pit term is its small sag, not the depth."""
    raw = patches_at(trench_terrain(0.02), [[0.0, 0.0]]).heightmap_raw_m
    sag_m = foothold_scorers.pit_depth_m(raw, 0.01)[0]
    radius = foothold_scorers.BALL_RADIUS_M
    assert 0.0 < sag_m <= radius - np.sqrt(radius**2 - 0.015**2) + 1e-9  # rims 1.5 cm apart/2
    assert RobotParams().foot_radius_m == foothold_scorers.BALL_RADIUS_M


def test_heuristic_reads_every_gap_floor_of_a_stones_terrain_as_bad():
    """Every pixel of gap floor (edges, junctions, middles) scores more than 6 cm; the stone
    tops well inside a stone score far less (the edge term still reads the tilt of the
    plane fitted over the patch, gaps included: about 3 cm)."""
    terrain = generate_terrain(TerrainConfig(size_px=SIZE_PX), 8, family=make_family('stones', 4))
    heights = terrain.heights_m
    rows, cols = np.mgrid[20:181:2, 20:181:2]
    rows, cols = rows.ravel(), cols.ravel()
    xy = np.column_stack(terrain.pixel_to_world(rows, cols))
    floor = heights[rows, cols] < 0.001
    stone_core = ndimage.binary_erosion(heights > 0.06, iterations=4)[rows, cols]
    scorer = make_scorer('heuristic', TerrainHeightSource(terrain))
    for heading in (0.0, 0.8):
        slip, valid = scorer('LF', heading, xy)
        assert valid.all() and floor.sum() > 1000 and stone_core.sum() > 1000
        assert np.mean(slip[floor] > 0.06) > 0.99
        assert np.median(slip[stone_core]) < 0.4 * np.median(slip[floor])
