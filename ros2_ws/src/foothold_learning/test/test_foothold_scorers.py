"""Closed-loop scorers: heuristic on planted edges and slopes, learned == offline models."""

from __future__ import annotations

from foothold_testing.learning_campaign import campaign_fixture  # noqa: F401 (fixture, OMP env)

# isort: split
import numpy as np
import pytest

from foothold_learning.closed_loop.foothold_scorers import TerrainHeightSource, make_scorer
from foothold_learning.dataset.build_config import DatasetConfig
from foothold_learning.dataset.heightmap import extract_patches, normalise_patches
from foothold_learning.errors import ModelFileError
from foothold_learning.models.cnn import load_cnn, predict_patches
from foothold_learning.models.svr import load_svr
from foothold_sim.terrain import Terrain

STEP_M = 0.06
SLOPE = 0.3  # rise per metre along +x


def planted_terrain(slope: float = 0.0) -> Terrain:
    """A 2 m square with a 6 cm step at x = 0 (rising along +x), optionally on a slope."""
    x = (np.arange(201) - 100) * 0.01
    heights = np.where(x >= 0.0, STEP_M, 0.0)[None, :] + slope * x[None, :]
    return Terrain('planted', np.repeat(heights, 201, axis=0) - heights.min(), 0.01)


def test_heuristic_scores_the_edge_and_ignores_a_slope():
    scorer = make_scorer('heuristic', TerrainHeightSource(planted_terrain(SLOPE)))
    points = np.array([[0.0, 0.0], [0.3, 0.0], [-0.3, 0.1]])
    slip, valid = scorer('LF', 0.0, points)
    assert valid.all()
    assert slip[0] > 0.8 * STEP_M  # the edge under the ball
    assert slip[1] < 0.01 and slip[2] < 0.01  # a uniform slope is not rough (detrended)


def test_points_off_the_map_and_nan_are_invalid():
    scorer = make_scorer('heuristic', TerrainHeightSource(planted_terrain()))
    slip, valid = scorer('LF', 0.0, np.array([[0.95, 0.0], [np.nan, 0.0], [0.2, 0.2]]))
    assert valid.tolist() == [False, False, True]
    assert np.isnan(slip[:2]).all()


def test_learned_scorers_equal_the_offline_models(campaign):
    terrain = planted_terrain()
    source = TerrainHeightSource(terrain)
    points = np.array([[0.0, 0.0], [0.013, -0.2], [-0.3, 0.25]])
    config = DatasetConfig()
    raw = extract_patches(terrain, points, np.full(3, 0.4), config)
    svr = make_scorer('svr', source, campaign.models)
    assert np.allclose(svr('RF', 0.4, points)[0], load_svr(campaign.models)[0].predict(raw))
    cnn = make_scorer('cnn', source, campaign.models)
    offline = predict_patches(load_cnn(campaign.models)[0], normalise_patches(raw, config))
    assert np.allclose(cnn('RF', 0.4, points)[0], offline, atol=1e-6)


def test_unknown_model_and_missing_folder_are_refused(tmp_path):
    source = TerrainHeightSource(planted_terrain())
    with pytest.raises(ModelFileError, match='unknown scorer model'):
        make_scorer('forest', source, tmp_path)
    with pytest.raises(ModelFileError, match='needs a models folder'):
        make_scorer('cnn', source, None)
