"""`evaluate`: the chapter 5 table on one validation set, figures, consistency checks."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # --import-mode=importlib
from learning_fixtures import campaign_fixture  # noqa: F401 (fixture, sets OMP env)

# isort: split
import shutil

import pytest

from foothold_learning.errors import ModelFileError
from foothold_learning.evaluation import EvaluationConfig, evaluate, load_models
from foothold_learning.splits import SplitConfig
from foothold_learning.synthetic import SyntheticConfig, write_synthetic
from foothold_learning.workflow import train

CURVE = EvaluationConfig(curve_fractions=(0.3, 1.0), curve_epochs=2)


def test_table_compares_mean_svr_cnn_on_the_same_sets_and_writes_figures(campaign, tmp_path):
    result = evaluate(campaign.dataset, campaign.models, tmp_path, CURVE, progress=False)
    table = result['table']
    assert {'val_balanced', 'test_balanced', 'val_natural', 'test_natural'} <= set(table)
    val = table['val_balanced']
    assert val['mean']['rmse_ratio_to_mean'] == pytest.approx(1.0)
    assert val['cnn']['rmse_m'] < val['svr']['rmse_m'] < val['mean']['rmse_m']
    assert val['svr']['n'] == val['cnn']['n'] == campaign.cnn_meta['split']['balanced']['val']
    assert val['cnn']['rmse_m'] == pytest.approx(
        campaign.cnn_meta['metrics']['val_balanced']['rmse_m'], abs=1e-7)
    for name in ('scatter_val.png', 'scatter_test.png', 'learning_curve.png',
                 'learning_curve.json', 'metrics.json', 'metrics.md'):
        assert (tmp_path / name).stat().st_size > 0
    curve = result['learning_curve']
    assert len(curve['n_train']) == len(curve['svr']) == len(curve['cnn']) == 2
    assert '| cnn |' in (tmp_path / 'metrics.md').read_text()


def test_models_trained_on_different_splits_are_refused(campaign, tmp_path):
    mixed = tmp_path / 'mixed'
    shutil.copytree(campaign.models, mixed)
    for name in ('svr.json', 'svr.joblib', 'svr_split.npz'):
        (mixed / name).unlink()
    train(campaign.dataset, 'svr', mixed, SplitConfig(seed=99), progress=False)
    with pytest.raises(ModelFileError, match='different splits'):
        load_models(mixed)


def test_evaluating_on_other_data_than_the_training_file_is_refused(campaign, tmp_path):
    other = write_synthetic(tmp_path / 'other.h5', SyntheticConfig(runs_per_terrain=2))
    with pytest.raises(ModelFileError, match='sha256'):
        evaluate(other, campaign.models, tmp_path / 'out', CURVE, progress=False)


def test_holdout_terrain_models_are_evaluated_on_that_terrain(campaign, tmp_path):
    split = SplitConfig(holdout_terrain='terrain02', seed=0)
    models = tmp_path / 'holdout'
    meta = train(campaign.dataset, 'svr', models, split, progress=False)
    assert meta['split']['config']['holdout_terrain'] == 'terrain02'
    result = evaluate(campaign.dataset, models, tmp_path / 'eval',
                      EvaluationConfig(learning_curve=False), progress=False)
    assert 'test_balanced' in result['table']
    assert 'held-out terrain terrain02' in (tmp_path / 'eval' / 'metrics.md').read_text()
