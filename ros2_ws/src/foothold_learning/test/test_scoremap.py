"""Score maps: patch convention, heading grid, fast path == thesis patch-by-patch path."""

from __future__ import annotations

from foothold_testing.learning_campaign import campaign_fixture  # noqa: F401 (fixture, OMP env)

# isort: split
import numpy as np
import pytest
import torch

from foothold_learning.errors import TerrainInputError
from foothold_learning.maps.terrain_scores import (
    as_terrain,
    extract_patches,
    heading_grid,
    rotate_terrain,
    score_grid_fast,
    score_patches_slow,
    score_terrain,
)
from foothold_learning.models.cnn import load_cnn
from foothold_learning.models.svr import load_svr
from foothold_testing.synthetic_datasets import synthetic_terrain

TOLERANCE_M = 1e-6


@pytest.fixture(scope='module')
def models(campaign):
    """The campaign's SVR pipeline and CNN."""
    return load_svr(campaign.models)[0], load_cnn(campaign.models)[0]


def test_patch_columns_point_along_the_heading_and_rows_to_the_left():
    heights = np.arange(60 * 60, dtype=np.float64).reshape(60, 60)
    centre = np.array([[30.0, 31.0]])
    np.testing.assert_array_equal(extract_patches(heights, centre, 0.0)[0], heights[20:40, 21:41])
    # Heading +90 deg (along +y = +row): column c is row 30 + (c - 10), row r is col 31 - (r - 10)
    patch = extract_patches(heights, centre, np.pi / 2)[0]
    assert patch[10, 15] == pytest.approx(heights[35, 31])
    assert patch[13, 10] == pytest.approx(heights[30, 28])


def test_heading_grid_is_the_terrain_at_heading_zero_and_maps_back_exactly():
    heights = synthetic_terrain(41, seed=0).astype(np.float64)
    grid = heading_grid(heights.shape, 0.0)
    assert grid.shape == heights.shape
    np.testing.assert_array_equal(rotate_terrain(heights, grid), heights)
    tilted = heading_grid(heights.shape, np.radians(37))
    rows, cols = tilted.to_terrain(np.array([3.0, 20.5]), np.array([7.0, 11.25]))
    i, j = tilted.from_terrain(rows, cols)
    np.testing.assert_allclose([i, j], [[3.0, 20.5], [7.0, 11.25]], atol=1e-12)
    assert min(tilted.shape) > 41


@pytest.mark.parametrize('heading_deg', [0.0, 37.0, 90.0, 225.0])
def test_fast_scores_equal_slow_patch_by_patch_scores(models, heading_deg):
    svr, cnn = models
    heights = synthetic_terrain(64, seed=5).astype(np.float64)
    heading = np.radians(heading_deg)
    grid = heading_grid(heights.shape, heading)
    # float64: the geometry must match exactly (the float32 map has its own test)
    fast = score_grid_fast(rotate_terrain(heights, grid), svr, cnn, svr_dtype=torch.float64)
    i, j = np.mgrid[
        grid.shape[0] // 2 - 8 : grid.shape[0] // 2 + 8,
        grid.shape[1] // 2 - 8 : grid.shape[1] // 2 + 8,
    ]
    centres = np.stack(grid.to_terrain(i.ravel(), j.ravel()), axis=1)
    slow = score_patches_slow(heights, centres, heading, svr, cnn)
    for name in ('svr', 'cnn'):
        region = fast[name][i, j].ravel()
        assert np.isfinite(region).sum() > 100
        np.testing.assert_array_equal(np.isfinite(region), np.isfinite(slow[name]))
        np.testing.assert_allclose(region, slow[name], atol=TOLERANCE_M, rtol=0)


@pytest.mark.slow
def test_at_heading_zero_terrain_cells_are_scored_exactly_as_the_thesis_did(models):
    svr, cnn = models
    heights = synthetic_terrain(48, seed=6)
    maps = score_terrain(heights, 0.0, svr, cnn, svr_dtype=torch.float64)
    rows, cols = np.mgrid[10:39, 10:39]
    centres = np.stack([rows.ravel(), cols.ravel()], axis=1).astype(np.float64)
    slow = score_patches_slow(heights, centres, 0.0, svr, cnn)
    for name in ('svr', 'cnn'):
        np.testing.assert_allclose(
            maps.scores[name][10:39, 10:39].ravel(), slow[name], atol=TOLERANCE_M, rtol=0
        )
        assert np.isnan(maps.scores[name][:10]).all()


def test_terrain_objects_arrays_and_npy_files_are_accepted(tmp_path):
    class FakeTerrain:
        terrain_id = 'fake'
        heights_m = np.zeros((30, 30), dtype=np.float32)
        resolution_m = 0.01

    assert as_terrain(FakeTerrain()).terrain_id == 'fake'
    assert as_terrain(np.zeros((25, 25))).heights_m.shape == (25, 25)
    np.save(tmp_path / 'field.npy', np.ones((22, 22)))
    assert as_terrain(tmp_path / 'field.npy').terrain_id == 'field'
    with pytest.raises(TerrainInputError, match='2D'):
        as_terrain(np.zeros(5))
    with pytest.raises(TerrainInputError, match='smaller than one patch'):
        score_terrain(np.zeros((10, 10)), 0.0)


def test_a_saved_foothold_sim_terrain_is_loaded_by_path(tmp_path):
    terrain_module = pytest.importorskip('foothold_sim.terrain')
    heights = synthetic_terrain(33, seed=8)
    terrain = terrain_module.Terrain(terrain_id='hills', heights_m=heights, resolution_m=0.01)
    path = terrain_module.save_terrain(terrain, tmp_path)
    loaded = as_terrain(path)
    assert loaded.terrain_id == 'hills' and loaded.resolution_m == pytest.approx(0.01)
    np.testing.assert_allclose(loaded.heights_m, heights, atol=1e-5)
    with pytest.raises(TerrainInputError, match='cannot load'):
        as_terrain(tmp_path / 'missing.png')
