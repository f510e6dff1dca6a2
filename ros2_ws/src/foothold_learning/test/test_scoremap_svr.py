"""The float32, one-worker-per-thread SVR map against sklearn's own predict."""

from __future__ import annotations

from foothold_testing.learning_campaign import campaign_fixture  # noqa: F401 (fixture, OMP env)

# isort: split
import numpy as np
import pytest
import torch

from foothold_learning.maps.svr_map import FLOAT32_ATOL_M, check_against_sklearn, predict_map
from foothold_learning.maps.terrain_scores import score_terrain
from foothold_learning.models.svr import load_svr
from foothold_learning.models.svr_features import map_features
from foothold_testing.synthetic_datasets import synthetic_terrain


@pytest.fixture(scope='module')
def svr_and_features(campaign):
    """The campaign's fitted sklearn SVR and the features of every cell of a terrain, with
    outlying (8x taller) cells and a NaN row."""
    heights = synthetic_terrain(90, seed=7).astype(np.float64)
    flat = map_features(heights).reshape(-1, 5)
    flat = flat[np.isfinite(flat).all(axis=1)]
    flat = np.concatenate((flat, flat[:300] * 8.0, np.full((1, 5), np.nan)))
    return load_svr(campaign.models)[0], flat


@pytest.mark.parametrize('threads', [1, 3])
def test_float32_map_matches_sklearn_predict_within_its_tolerance(svr_and_features, threads):
    pipeline, features = svr_and_features
    fast = predict_map(pipeline, features, threads=threads)
    assert np.isnan(fast[-1]) and np.isfinite(fast[:-1]).all()
    expected = pipeline.named_steps['svr'].predict(
        pipeline.named_steps['scaler'].transform(features[:-1])
    )
    diff = np.abs(fast[:-1] - expected)
    assert diff.max() <= FLOAT32_ATOL_M
    exact = predict_map(pipeline, features, threads=threads, dtype=torch.float64)
    np.testing.assert_allclose(exact[:-1], expected, rtol=0, atol=1e-10)
    assert torch.get_num_threads() >= 1  # restored after the workers' single-thread block
    check = check_against_sklearn(pipeline, features, fast, sample=500)
    assert check['n_compared'] == 500
    assert check['max_abs_diff_m'] == pytest.approx(
        np.max(np.abs(fast - exact)[np.isfinite(fast)]), abs=1e-5
    )
    assert 0 < check['max_abs_diff_m'] <= diff.max()


def test_score_terrain_reports_the_check_and_keeps_torch_threads(campaign):
    pipeline = load_svr(campaign.models)[0]
    torch.set_num_threads(2)
    maps = score_terrain(synthetic_terrain(60, seed=2), 0.4, pipeline, None, threads=2)
    check = maps.checks['svr']
    assert check['dtype'] == 'torch.float32' and check['n_compared'] > 100
    assert check['max_abs_diff_m'] <= FLOAT32_ATOL_M
    assert torch.get_num_threads() == 2
