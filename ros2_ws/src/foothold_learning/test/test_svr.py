"""SVR baseline: thesis settings, beats the mean, fast predict == sklearn, files round-trip."""

from __future__ import annotations

from foothold_testing.learning_campaign import campaign_fixture  # noqa: F401 (fixture, OMP env)

# isort: split
import numpy as np
import pytest

from foothold_learning.dataset.reader import load_dataset
from foothold_learning.errors import ModelFileError
from foothold_learning.models.svr import (
    PREDICT_BLOCK_ELEMENTS,
    SvrConfig,
    fit_svr,
    load_svr,
    make_svr_pipeline,
    n_support_vectors,
    predict_from_features,
    save_svr,
)
from foothold_learning.models.svr_features import FEATURE_NAMES, patch_features


def test_default_pipeline_is_the_thesis_svr():
    pipeline = make_svr_pipeline()
    assert [name for name, _ in pipeline.steps] == ['features', 'scaler', 'svr']
    svr = pipeline.named_steps['svr']
    assert (svr.kernel, svr.C, svr.epsilon) == ('rbf', 1.0, 1e-5)


def test_svr_beats_the_mean_predictor_on_the_planted_signal(campaign):
    val = campaign.svr_meta['metrics']['val_balanced']
    assert val['rmse_m'] < 0.8 * val['mean_rmse_m']
    assert campaign.svr_meta['dataset']['sha256'] == load_dataset(campaign.dataset).sha256


def test_chunked_rbf_expansion_equals_sklearn_predict(campaign):
    pipeline, _ = load_svr(campaign.models)
    dataset = load_dataset(campaign.dataset)
    patches = dataset.heightmap_raw_m[:700]
    features = patch_features(patches)
    features[3] = np.nan
    expected = pipeline.predict(np.delete(patches, 3, axis=0))
    fast = predict_from_features(pipeline, features)
    assert np.isnan(fast[3])
    np.testing.assert_allclose(np.delete(fast, 3), expected, rtol=0, atol=1e-12)


def test_blocked_rbf_expansion_equals_sklearn_on_thousands_of_patches(campaign):
    """Many blocks (incl. a partial last one) and outlying patches: the score-map fast path."""
    pipeline, _ = load_svr(campaign.models)
    patches = load_dataset(campaign.dataset).heightmap_raw_m.astype(np.float64)
    rng = np.random.default_rng(0)
    patches = np.concatenate((patches, patches[:500] * rng.uniform(0.0, 8.0, (500, 1, 1))))
    assert patches.shape[0] >= 2000
    rows_per_block = PREDICT_BLOCK_ELEMENTS // n_support_vectors(pipeline)
    assert patches.shape[0] % rows_per_block and patches.shape[0] > 10 * rows_per_block
    progress = Counter()
    fast = predict_from_features(pipeline, patch_features(patches), progress=progress)
    np.testing.assert_allclose(fast, pipeline.predict(patches), rtol=0, atol=1e-9)
    assert progress.n == patches.shape[0]


class Counter:
    """The part of a tqdm bar predict_from_features uses."""

    n = 0

    def update(self, rows: int) -> None:
        self.n += rows


def test_saved_svr_loads_and_predicts_the_same(campaign, tmp_path):
    pipeline, meta = load_svr(campaign.models)
    assert meta['features'] == list(FEATURE_NAMES)
    assert meta['config']['epsilon'] == 1e-5 and 'feature_definition' in meta
    save_svr(tmp_path, pipeline, {'note': 'copy'})
    again, meta_again = load_svr(tmp_path)
    patches = load_dataset(campaign.dataset).heightmap_raw_m[:200]
    np.testing.assert_array_equal(again.predict(patches), pipeline.predict(patches))
    assert meta_again['n_support_vectors'] == meta['n_support_vectors']


def test_saving_refuses_to_overwrite_and_loading_names_the_missing_files(tmp_path, campaign):
    pipeline, _ = load_svr(campaign.models)
    save_svr(tmp_path, pipeline, {})
    with pytest.raises(Exception, match='exists'):
        save_svr(tmp_path, pipeline, {})
    with pytest.raises(ModelFileError, match='svr.joblib'):
        load_svr(tmp_path / 'empty')


def test_a_model_folder_saved_before_the_stage_layout_still_loads(campaign, tmp_path, monkeypatch):
    """svr.joblib names PatchFeatures under its module of then, foothold_learning.svr."""
    import sys

    import joblib

    from foothold_learning.models import svr as svr_module

    pipeline, _ = load_svr(campaign.models)
    monkeypatch.setattr(svr_module.PatchFeatures, '__module__', 'foothold_learning.svr')
    monkeypatch.setitem(sys.modules, 'foothold_learning.svr', svr_module)
    save_svr(tmp_path, pipeline, {'note': 'old layout'})
    monkeypatch.undo()
    assert b'foothold_learning.svr\x94' in (tmp_path / 'svr.joblib').read_bytes()
    assert 'foothold_learning.svr' not in sys.modules
    with pytest.raises(ModuleNotFoundError):
        joblib.load(tmp_path / 'svr.joblib')  # what load_svr has to get around
    old, _ = load_svr(tmp_path)
    patches = load_dataset(campaign.dataset).heightmap_raw_m[:50]
    np.testing.assert_array_equal(old.predict(patches), pipeline.predict(patches))
    assert 'foothold_learning.svr' not in sys.modules  # the alias lives only while loading


def test_grid_search_reports_the_grid_and_uses_groups():
    rng = np.random.default_rng(0)
    patches = rng.uniform(0, 0.06, (120, 20, 20))
    slip = patch_features(patches)[:, 3] * 0.5 + rng.normal(0, 0.001, 120)
    groups = np.repeat(np.arange(6), 20)
    config = SvrConfig(grid_search=True, grid={'svr__C': (0.1, 1.0), 'svr__epsilon': (1e-5,)})
    pipeline, report = fit_svr(patches, slip, groups, config)
    assert report['cv'] == 'GroupKFold by run_id'
    assert report['grid'] == {'svr__C': [0.1, 1.0], 'svr__epsilon': [1e-5]}
    assert len(report['results']) == 2
    assert report['best_params']['svr__C'] == pipeline.named_steps['svr'].C
