"""CLI smoke: train -> evaluate -> scoremap -> report on a tiny dataset, and error exits."""

from __future__ import annotations

import foothold_testing.learning_campaign  # noqa: F401 (sets the OMP env before torch)

# isort: split
import argparse
import json

import numpy as np
import pytest

from foothold_learning.learning_cli import main, register
from foothold_testing.synthetic_datasets import SyntheticConfig, synthetic_terrain, write_synthetic

TINY = SyntheticConfig(n_terrains=2, runs_per_terrain=6, seed=1)


def test_register_adds_the_four_subcommands():
    parser = argparse.ArgumentParser(prog='foothold')
    subparsers = parser.add_subparsers(dest='command')
    register(subparsers)
    assert set(subparsers.choices) >= {'train', 'evaluate', 'scoremap', 'report'}
    args = parser.parse_args(['train', 'd.h5', '--model', 'svr', '--out', 'm'])
    assert callable(args.func) and args.filters is None and args.seed == 0


@pytest.mark.slow
def test_train_evaluate_scoremap_report_write_their_files(tmp_path, capsys):
    dataset = write_synthetic(tmp_path / 'dataset.h5', TINY)
    models, evaluation = tmp_path / 'models', tmp_path / 'evaluation'
    scoremaps = tmp_path / 'scoremaps'
    np.save(tmp_path / 'hills.npy', synthetic_terrain(60, seed=2))
    assert (
        main(
            [
                'train',
                str(dataset),
                '--model',
                'both',
                '--out',
                str(models),
                '--epochs',
                '2',
                '--seed',
                '3',
                '--quiet',
                '--filters',
                'first_last',
                'short_run',
                'after_slip',
                'short_touchdown',
            ]
        )
        == 0
    )
    assert 'validation RMSE' in capsys.readouterr().out
    for name in (
        'svr.joblib',
        'svr.json',
        'svr_split.npz',
        'cnn.pt',
        'cnn.json',
        'cnn_split.npz',
        'cnn_training.png',
    ):
        assert (models / name).stat().st_size > 0, name
    assert json.loads((models / 'cnn.json').read_text())['seed'] == 3
    assert (
        main(
            [
                'evaluate',
                '--dataset',
                str(dataset),
                '--models',
                str(models),
                '--out',
                str(evaluation),
                '--curve-fractions',
                '0.5',
                '1.0',
                '--curve-seeds',
                '2',
                '--quiet',
            ]
        )
        == 0
    )
    assert '| svr |' in capsys.readouterr().out
    for name in ('metrics.json', 'metrics.md', 'scatter_val.png', 'learning_curve.png'):
        assert (evaluation / name).stat().st_size > 0, name
    assert (
        main(
            [
                'scoremap',
                str(tmp_path / 'hills.npy'),
                '--models',
                str(models),
                '--heading',
                '0',
                '45',
                '--out',
                str(scoremaps),
                '--slow-region',
                '6',
                '--zoom-centre',
                '0.1',
                '-0.05',
                '--zoom-size-m',
                '0.2',
                '--quiet',
            ]
        )
        == 0
    )
    for stem in ('scoremap_hills_0deg', 'scoremap_hills_45deg'):
        summary = json.loads((scoremaps / f'{stem}.json').read_text())
        assert (
            summary['slow_check']['cnn']['allclose'] and summary['slow_check']['svr']['allclose']
        )
        with np.load(scoremaps / f'{stem}.npz') as maps:
            assert maps['svr'].shape == maps['cnn'].shape == (60, 60)
        assert (scoremaps / f'{stem}.png').stat().st_size > 0
        assert summary['zoom'] == {'centre_xy_m': [0.1, -0.05], 'size_m': 0.2}
        assert (scoremaps / f'{stem}_zoom.png').stat().st_size > 0
    assert main(['report', '--campaign', str(tmp_path)]) == 0
    page = (tmp_path / 'report.html').read_text()
    assert page.count('data:image/png;base64,') >= 8  # incl. both zoom windows
    assert 'alt="scoremap_hills_45deg zoom"' in page
    assert 'RMSE / mean RMSE' in page and 'Score maps' in page and 'terrain01' in page


# (argv with {tmp} for the test's folder, words the one error line must hold)
BAD_CALLS = {
    'train_missing_dataset': (
        'train {tmp}/missing.h5 --model svr --out {tmp}/m',
        ('foothold train: error:', 'does not exist'),
    ),
    'evaluate_missing_dataset': (
        'evaluate --dataset {tmp}/missing.h5 --models {tmp} --out {tmp}/e',
        ('foothold evaluate: error:', 'does not exist'),
    ),
    'report_missing_models': (
        'report --models {tmp}/nothing',
        ('foothold report: error:', 'does not exist'),
    ),
    'zoom_too_small': (
        'scoremap {tmp}/flat.npy --models {tmp} --heading 0 --out {tmp} --zoom-size-m 0',
        ('--zoom-size-m 0 is smaller than',),
    ),
    'zoom_off_the_terrain': (
        'scoremap {tmp}/flat.npy --models {tmp} --heading 0 --out {tmp} --zoom-centre 5 0',
        ('off the terrain',),
    ),
}


def test_state_inputs_on_a_dataset_without_state_ask_for_a_rebuild(tmp_path, capsys):
    dataset = write_synthetic(tmp_path / 'v2.h5', TINY)  # no other_feet_position_m
    argv = f'train {dataset} --model both --inputs patch+state --out {tmp_path}/m --quiet'
    assert main(argv.split()) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert 'no robot state' in err and 'rebuild it with `foothold dataset`' in err, err
    assert not (tmp_path / 'm').exists()


@pytest.mark.parametrize('case', sorted(BAD_CALLS))
def test_errors_become_one_line_and_exit_code_2(case, tmp_path, capsys):
    argv, words = BAD_CALLS[case]
    np.save(tmp_path / 'flat.npy', np.zeros((60, 60)))
    assert main(argv.format(tmp=tmp_path).split()) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert all(word in err for word in words), err


def test_training_twice_into_one_directory_needs_overwrite(tmp_path, capsys):
    dataset = write_synthetic(tmp_path / 'd.h5', TINY)
    argv = ['train', str(dataset), '--model', 'svr', '--out', str(tmp_path / 'm'), '--quiet']
    assert main(argv) == 0
    assert main(argv) == 2
    assert 'pass --overwrite' in capsys.readouterr().err
    assert main([*argv, '--overwrite']) == 0


def test_train_cnn_variant_modern_records_its_architecture(tmp_path):
    dataset = write_synthetic(tmp_path / 'd.h5', TINY)
    assert (
        main(
            [
                'train',
                str(dataset),
                '--model',
                'cnn',
                '--out',
                str(tmp_path / 'm'),
                '--cnn-variant',
                'modern',
                '--epochs',
                '1',
                '--quiet',
            ]
        )
        == 0
    )
    architecture = json.loads((tmp_path / 'm' / 'cnn.json').read_text())['architecture']
    assert architecture['padding'] == 'replicate' and architecture['batch_norm'] is True
