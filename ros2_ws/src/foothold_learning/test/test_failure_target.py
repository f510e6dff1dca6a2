"""`--target failure`: both model kinds as classifiers, evaluated by ranking and calibration
against the constant training failure rate; datasets without the label are refused."""

from __future__ import annotations

import foothold_testing.learning_campaign  # noqa: F401 (sets the OMP env before torch)

# isort: split
import json

import h5py
import numpy as np
import pytest

from foothold_learning import contract
from foothold_learning.dataset.reader import TARGET_FAILURE, load_dataset
from foothold_learning.evaluation.metrics import calibration_metrics
from foothold_learning.learning_cli import main
from foothold_testing.synthetic_datasets import SyntheticConfig, write_synthetic

SMALL = SyntheticConfig(n_terrains=2, runs_per_terrain=8, seed=4)
FAILURE_SLIP_M = 0.03  # the planted edge signal makes these footholds fail


def _with_outcome(path):
    """Add the schema-3 outcome columns: failure where the planted slip is large."""
    with h5py.File(path, 'a') as handle:
        group = handle['footholds']
        failure = group['slip_m'][()] > FAILURE_SLIP_M
        cause = np.where(failure, contract.FAILURE_CAUSES.index(contract.CAUSE_EDGE_SLIP), 0)
        group.create_dataset('failure', data=failure.astype(np.uint8))
        group.create_dataset('failure_cause', data=cause.astype(np.uint8))
        handle.attrs['schema_version'] = 3
    return path


def test_calibration_metrics_of_perfect_constant_and_binned_predictions() -> None:
    y = np.array([0, 0, 1, 1, 0, 1, 0, 0, 0, 1], dtype=float)
    perfect = calibration_metrics(y, y)
    assert perfect['brier'] == 0.0 and perfect['ece'] == 0.0
    constant = calibration_metrics(np.full(10, 0.4), y)
    assert constant['brier'] == pytest.approx(0.24)  # rate 0.4: p (1 - p)
    assert constant['ece'] == pytest.approx(0.0)
    bins = constant['reliability']
    assert len(bins) == 10 and bins[4]['n'] == 10 and bins[4]['rate'] == pytest.approx(0.4)
    assert sum(b['n'] for b in bins) == 10


def test_the_failure_target_loads_the_outcome_as_0_1(tmp_path) -> None:
    path = _with_outcome(write_synthetic(tmp_path / 'd.h5', SMALL))
    dataset = load_dataset(path, TARGET_FAILURE)
    assert dataset.target == TARGET_FAILURE
    assert set(np.unique(dataset.slip_m)) == {0.0, 1.0}
    np.testing.assert_array_equal(dataset.slip_m, dataset.failure.astype(np.float32))


def test_a_dataset_without_the_outcome_label_is_refused_with_exit_2(tmp_path, capsys) -> None:
    old = write_synthetic(tmp_path / 'old.h5', SMALL)  # schema before the outcome label
    assert load_dataset(old).failure is None  # it still reads
    argv = ['train', str(old), '--model', 'svr', '--out', str(tmp_path / 'm'), '--quiet']
    assert main([*argv, '--target', 'failure']) == 2
    err = capsys.readouterr().err
    assert 'no outcome label' in err and 'rebuild it' in err
    assert not (tmp_path / 'm' / 'svr.joblib').exists()


@pytest.mark.slow
def test_both_kinds_train_as_classifiers_and_evaluate_reports_auc_ap_and_calibration(
    tmp_path, capsys
):
    path = _with_outcome(write_synthetic(tmp_path / 'd.h5', SMALL))
    models, evaluation = tmp_path / 'models', tmp_path / 'evaluation'
    train = ['train', str(path), '--model', 'both', '--out', str(models), '--quiet']
    assert main([*train, '--target', 'failure', '--epochs', '6', '--seed', '2']) == 0
    assert 'Brier' in capsys.readouterr().out
    svr_meta = json.loads((models / 'svr.json').read_text())
    cnn_meta = json.loads((models / 'cnn.json').read_text())
    assert svr_meta['dataset']['target'] == cnn_meta['dataset']['target'] == 'failure'
    assert 'LogisticRegression' in svr_meta['estimator']
    assert 'BCE' in cnn_meta['loss'] and 'logit' in cnn_meta['output']
    assert 'val_log_loss' in cnn_meta['history'][0]
    evaluate = ['evaluate', '--dataset', str(path), '--models', str(models)]
    assert main([*evaluate, '--out', str(evaluation), '--quiet']) == 0
    out = capsys.readouterr().out
    assert 'Calibration of P(failure)' in out and 'Reliability' in out
    assert 'Failure ranking' in out and 'heavy slips' not in out
    result = json.loads((evaluation / 'metrics.json').read_text())
    assert result['dataset']['target'] == 'failure'
    assert 'learning_curve' not in result
    card = result['table']['val_natural']
    for model in ('svr', 'cnn'):
        ranking = card['ranking'][model]
        assert ranking['roc_auc'] > 0.6, model  # the planted edges make footholds fail
        assert ranking['average_precision'] > card['heavy_rate'], model
        assert 0.0 <= card['calibration'][model]['brier'] <= 1.0
    # The logistic line beats the constant training failure rate on the Brier score.
    assert card['calibration']['svr']['brier'] < card['calibration']['mean']['brier']
    assert card['calibration']['mean']['ece'] < 0.2  # the constant is the training rate
