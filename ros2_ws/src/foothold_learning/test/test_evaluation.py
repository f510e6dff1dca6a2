"""`evaluate`: scorecards with same-kind baselines, figures, learning curve, consistency."""

from __future__ import annotations

from foothold_testing.learning_campaign import campaign_fixture  # noqa: F401 (fixture, OMP env)

# isort: split
import shutil

import h5py
import numpy as np
import pytest

from foothold_learning.dataset.reader import load_dataset
from foothold_learning.errors import ModelFileError
from foothold_learning.evaluation.evaluate_command import evaluate
from foothold_learning.evaluation.evaluation_configs import EvaluationConfig
from foothold_learning.evaluation.metrics import rmse
from foothold_learning.models.model_directory import load_models
from foothold_learning.models.splits import SplitConfig
from foothold_learning.models.train_command import load_splits, train
from foothold_testing.synthetic_datasets import SyntheticConfig, write_synthetic

CURVE = EvaluationConfig(curve_fractions=(0.3, 1.0), curve_seeds=2)


@pytest.mark.slow
def test_table_compares_baselines_svr_cnn_on_the_same_sets_and_writes_figures(campaign, tmp_path):
    """Also: the learning curve retrains every point with the full budget, several seeds."""
    result = evaluate(campaign.dataset, campaign.models, tmp_path, CURVE, progress=False)
    table = result['table']
    assert {'val_balanced', 'test_balanced', 'val_natural', 'test_natural'} <= set(table)
    val = table['val_balanced']['regression']
    assert val['mean']['rmse_ratio_to_mean'] == pytest.approx(1.0)
    assert val['cnn']['rmse_m'] < val['svr']['rmse_m'] < val['mean']['rmse_m']
    assert val['svr']['n'] == val['cnn']['n'] == campaign.cnn_meta['split']['balanced']['val']
    assert val['cnn']['rmse_m'] == pytest.approx(
        campaign.cnn_meta['metrics']['val_balanced']['rmse_m'], abs=1e-7
    )
    for name in (
        'scatter_val.png',
        'scatter_test.png',
        'learning_curve.png',
        'learning_curve.json',
        'metrics.json',
        'metrics.md',
    ):
        assert (tmp_path / name).stat().st_size > 0
    text = (tmp_path / 'metrics.md').read_text()
    assert '| cnn |' in text and 'median of natural training set' in text
    assert 'ROC-AUC' in text and 'riskiest 10 %' in text
    _check_learning_curve(result['learning_curve'], campaign)


@pytest.mark.slow
def test_natural_set_baselines_are_the_natural_training_mean_and_median(campaign, tmp_path):
    result = evaluate(
        campaign.dataset,
        campaign.models,
        tmp_path,
        EvaluationConfig(learning_curve=False),
        progress=False,
    )
    dataset = load_dataset(campaign.dataset)
    splits = load_splits(campaign.models / 'cnn_split.npz')
    natural = dataset.slip_m[splits['natural']['train']].astype(np.float64)
    balanced = dataset.slip_m[splits['balanced']['train']].astype(np.float64)
    assert abs(natural.mean() - balanced.mean()) > 1e-3  # the bias the issue found
    for key in ('val_natural', 'test_natural'):
        card = result['table'][key]
        assert card['baseline']['kind'] == 'natural'
        assert card['baseline']['mean_m'] == pytest.approx(natural.mean(), abs=1e-9)
        assert card['baseline']['median_m'] == pytest.approx(np.median(natural), abs=1e-9)
        target = dataset.slip_m[splits['natural'][key.split('_')[0]]]
        assert card['regression']['mean']['rmse_m'] == pytest.approx(
            rmse(np.full(target.size, natural.mean()), target), abs=1e-9
        )
        assert set(card['ranking']) == {'svr', 'cnn'}
    assert result['table']['val_balanced']['baseline']['mean_m'] == pytest.approx(
        balanced.mean(), abs=1e-9
    )
    assert 'ranking' not in result['table']['val_balanced']
    # the model sidecars use the same-kind baseline too
    sidecar = campaign.cnn_meta['metrics']['val_natural']
    assert sidecar['mean_rmse_m'] == pytest.approx(
        result['table']['val_natural']['regression']['mean']['rmse_m'], abs=1e-9
    )


def _check_learning_curve(curve: dict, campaign) -> None:
    """Every point trained with the models' budget, per seed, with error bars."""
    assert curve['seeds'] == [0, 1]
    assert curve['cnn_budget']['epochs'] == campaign.cnn_meta['train_config']['epochs']
    assert (
        curve['cnn_budget']['patience_epochs']
        == campaign.cnn_meta['train_config']['patience_epochs']
    )
    for name in ('mean', 'svr', 'cnn'):
        values = curve['rmse_m'][name]
        assert np.asarray(values['per_seed']).shape == (2, 2)
        assert values['std'][0] > 0  # different subsets per seed
    # seed 0 at the full training set repeats the models' own training
    metrics = campaign.cnn_meta['metrics']['val_balanced']
    assert curve['rmse_m']['cnn']['per_seed'][0][-1] == pytest.approx(metrics['rmse_m'], abs=1e-6)
    assert curve['rmse_m']['svr']['std'][-1] == pytest.approx(0.0, abs=1e-12)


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
    result = evaluate(
        campaign.dataset,
        models,
        tmp_path / 'eval',
        EvaluationConfig(learning_curve=False),
        progress=False,
    )
    assert 'test_balanced' in result['table']
    assert 'held-out terrain terrain02' in (tmp_path / 'eval' / 'metrics.md').read_text()


def test_evaluate_scores_the_label_the_models_learnt_and_refuses_another(tmp_path):
    path = write_synthetic(tmp_path / 'both.h5', SyntheticConfig(runs_per_terrain=4, seed=3))
    with h5py.File(path, 'r+') as h5:  # a ball-centre label beside the contact label
        group = h5['footholds']
        group['foot_slip_m'] = group['slip_m'][()] * 0.5
        group['has_foot_centre'] = np.ones(group['slip_m'].shape[0], dtype=np.uint8)
    assert load_dataset(path).target == 'foot'  # the default when the file has both labels
    contact = load_dataset(path, 'contact')
    models = tmp_path / 'models'
    train(path, 'svr', models, SplitConfig(seed=0), progress=False, dataset=contact)
    result = evaluate(path, models, tmp_path / 'eval', EvaluationConfig(learning_curve=False))
    assert result['dataset']['target'] == 'contact'
    rows = load_splits(models / 'svr_split.npz')['natural']['train']
    baseline = result['table']['val_natural']['baseline']
    assert baseline['mean_m'] == pytest.approx(contact.slip_m[rows].astype(np.float64).mean())
    with pytest.raises(ModelFileError, match='learnt the .contact. label.*--target contact'):
        evaluate(
            path, models, tmp_path / 'foot', EvaluationConfig(learning_curve=False), target='foot'
        )
    assert not (tmp_path / 'foot' / 'metrics.json').exists()
