"""Leave-one-terrain-out: folds, per-fold baselines, files and the CLI."""

from __future__ import annotations

import foothold_testing.learning_campaign  # noqa: F401 (sets the OMP env before torch)

# isort: split
import json
from pathlib import Path

import numpy as np
import pytest

from foothold_learning.dataset.reader import load_dataset
from foothold_learning.errors import DatasetError, SplitError
from foothold_learning.evaluation.crossval import (
    CrossValConfig,
    cross_validate_terrain,
    terrain_folds,
)
from foothold_learning.learning_cli import main
from foothold_learning.models.splits import SplitConfig
from foothold_learning.reporting.report_command import ReportInputs, write_report
from foothold_testing.synthetic_datasets import SyntheticConfig, write_synthetic

FOUR_TERRAINS = SyntheticConfig(n_terrains=4, runs_per_terrain=5, seed=4)


@pytest.fixture(scope='module', name='dataset_path')
def dataset_fixture(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_synthetic(tmp_path_factory.mktemp('loto') / 'dataset.h5', FOUR_TERRAINS)


def test_every_terrain_is_held_out_exactly_once_and_folds_never_share_a_terrain(dataset_path):
    dataset = load_dataset(dataset_path)
    folds = terrain_folds(dataset, SplitConfig(seed=1))
    held = [terrain for terrain, _ in folds]
    assert sorted(held) == sorted(set(dataset.terrain_id)) and len(held) == len(set(held))
    for terrain, splits in folds:
        for kind in (splits.natural, splits.balanced):
            assert set(dataset.terrain_id[kind['test']]) == {terrain}
            assert terrain not in set(dataset.terrain_id[kind['train']])
            assert terrain not in set(dataset.terrain_id[kind['val']])
            assert not set(dataset.run_id[kind['train']]) & set(dataset.run_id[kind['val']])
        assert splits.natural['test'].size == int(
            ((dataset.terrain_id == terrain) & (dataset.filter_flags == 0)).sum()
        )


def test_one_terrain_cannot_be_cross_validated(tmp_path):
    path = write_synthetic(tmp_path / 'one.h5', SyntheticConfig(n_terrains=1, runs_per_terrain=4))
    with pytest.raises(SplitError, match='at least 2 terrains'):
        terrain_folds(load_dataset(path), SplitConfig())


@pytest.mark.slow
def test_cli_cross_validates_both_cnn_variants_against_the_svr(dataset_path, tmp_path, capsys):
    out = tmp_path / 'cv'
    cross_validate = [
        'evaluate',
        '--dataset',
        str(dataset_path),
        '--cross-validate',
        'terrain',
        '--out',
        str(out),
        '--quiet',
    ]
    quick = ['--epochs', '3', '--patience', '2', '--bootstrap', '500']
    assert main([*cross_validate, *quick]) == 0
    printed = capsys.readouterr().out
    assert 'Paired comparisons across folds' in printed and 'cnn_modern' in printed
    result = json.loads((out / 'crossval.json').read_text())
    assert (out / 'crossval.png').stat().st_size > 0
    assert (out / 'crossval.md').read_text() in printed
    assert [f['terrain'] for f in result['folds']] == [f'terrain{i:02d}' for i in range(4)]
    assert result['models'] == ['svr', 'cnn_thesis', 'cnn_modern']
    assert result['dataset']['target'] == 'contact'  # the synthetic file has no ball label
    assert 'label `--target contact` (slip_m, contact point)' in printed
    primary = [c for c in result['comparisons'] if c['primary']]
    assert {(c['a'], c['b']) for c in primary} == {('cnn_thesis', 'svr'), ('cnn_modern', 'svr')}
    # 4 folds cannot reach sign-test p < 0.05, so no sentence may call a model better
    assert all(c['n_folds'] == 4 and c['verdict'].startswith('no claim') for c in primary)
    dataset = load_dataset(dataset_path)
    for fold, (terrain, splits) in zip(result['folds'], terrain_folds(dataset, SplitConfig())):
        assert fold['terrain'] == terrain
        card = fold['sets']['test_natural']
        natural_train = dataset.slip_m[splits.natural['train']].astype(np.float64)
        assert card['baseline']['mean_m'] == pytest.approx(natural_train.mean(), abs=1e-9)
        assert card['n'] == splits.natural['test'].size
        assert set(card['ranking']) == {'svr', 'cnn_thesis', 'cnn_modern'}
    page = write_report(ReportInputs(evaluation=out), tmp_path / 'report.html').read_text()
    assert 'Leave-one-terrain-out cross-validation (4 folds)' in page
    assert main(cross_validate) == 2  # refuses to overwrite


# Options of the other mode: refused before the dataset is read ({tmp}: the test's folder).
WRONG_MODE_CALLS = {
    'cross_validate_with_models': (
        '--cross-validate terrain --models {tmp} --out {tmp}/x',
        'drop --models',
    ),
    'training_option_without_cross_validate': (
        '--models {tmp} --out {tmp}/x --epochs 3',
        '--epochs only apply with --cross-validate',
    ),
    'curve_option_with_cross_validate': (
        '--cross-validate terrain --out {tmp}/x --curve-seeds 2',
        '--curve-seeds set the learning curve',
    ),
}


@pytest.mark.parametrize('case', sorted(WRONG_MODE_CALLS))
def test_options_of_the_other_mode_are_refused(case, tmp_path, capsys):
    options, message = WRONG_MODE_CALLS[case]
    argv = ['evaluate', '--dataset', str(tmp_path / 'ds.h5')]
    assert main([*argv, *options.format(tmp=tmp_path).split()]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / 'x').exists()


def test_a_boundary_above_every_label_is_a_clear_error(dataset_path, tmp_path):
    config = CrossValConfig(split=SplitConfig(boundary_m=1.0))
    with pytest.raises(SplitError, match='lower --boundary-m'):
        cross_validate_terrain(dataset_path, tmp_path, config, progress=False)
    assert not (tmp_path / 'crossval.json').exists()


STATE_TERRAINS = SyntheticConfig(n_terrains=3, runs_per_terrain=6, seed=12, with_state=True)


def test_state_and_per_foot_arms_are_compared_with_the_pooled_patch_model(tmp_path):
    path = write_synthetic(tmp_path / 'state.h5', STATE_TERRAINS)
    config = CrossValConfig(
        split=SplitConfig(seed=0), cnn_variants=(), arms=('state', 'per_foot'), n_bootstrap=200
    )
    result = cross_validate_terrain(path, tmp_path / 'cv', config, progress=False)
    assert result['models'] == ['svr', 'svr+state', 'svr+per_foot']
    pairs = {(c['a'], c['b']) for c in result['comparisons']}
    assert {('svr+state', 'svr'), ('svr+per_foot', 'svr')} <= pairs
    for fold in result['folds']:
        assert sorted(fold['training']['svr+per_foot']['per_foot']) == [0, 1, 2, 3]
        rmse = fold['sets']['test_natural']['regression']
        # the planted slip that only the state shows: the state arm wins on every terrain
        assert rmse['svr+state']['rmse_m'] < rmse['svr']['rmse_m'], fold['terrain']
        assert np.isfinite(rmse['svr+per_foot']['rmse_m'])
    assert (tmp_path / 'cv' / 'crossval.md').read_text().count('svr+per_foot') >= 1


def test_the_state_arm_on_a_dataset_without_state_asks_for_a_rebuild(dataset_path, tmp_path):
    config = CrossValConfig(cnn_variants=(), arms=('state',), n_bootstrap=10)
    with pytest.raises(DatasetError, match='rebuild it'):
        cross_validate_terrain(dataset_path, tmp_path / 'cv', config, progress=False)
