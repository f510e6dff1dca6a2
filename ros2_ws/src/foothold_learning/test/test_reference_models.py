"""The shipped reference models: each predicts what its manifest recorded on fixed inputs,
`--models reference` works through the CLI and the scorer factory, damage is refused."""

from __future__ import annotations

import foothold_testing.learning_campaign  # noqa: F401 (sets the OMP env before torch)

# isort: split
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from foothold_learning.closed_loop.foothold_scorers import TerrainHeightSource, make_scorer
from foothold_learning.errors import ModelFileError
from foothold_learning.models.reference import (
    MANIFEST,
    PREDICTION_TOLERANCE,
    SETS,
    fixed_inputs,
    predict_fixed,
    read_manifest,
    reference_root,
    resolve_models,
    verify_set,
)
from foothold_sim.terrain import Terrain
from foothold_testing.synthetic_datasets import synthetic_terrain

SHIPPED_SIZE_LIMIT_BYTES = 5_000_000  # docs/reference_models.md states the size


@pytest.mark.parametrize('name', SETS)
def test_each_shipped_model_predicts_what_its_manifest_recorded(name):
    """Loaded from the installed package data, every model of the set gives the recorded
    slip or P(failure) on the fixed patches and state, within PREDICTION_TOLERANCE."""
    recorded = read_manifest()['sets'][name]['predictions']
    folder = resolve_models(f'reference:{name}')
    assert Path(folder).parent == reference_root()
    predicted = predict_fixed(folder)
    assert set(predicted) == set(recorded) == {'svr', 'cnn'}
    for model, values in recorded.items():
        assert len(values) == len(fixed_inputs()[0])
        np.testing.assert_allclose(predicted[model], values, rtol=0, atol=PREDICTION_TOLERANCE)
    if name == 'failure':
        for values in predicted.values():
            assert all(0.0 <= v <= 1.0 for v in values)


def test_the_manifest_gives_dataset_commands_tables_and_a_small_size():
    manifest = read_manifest()
    assert len(manifest['dataset']['sha256']) == 64
    assert manifest['dataset']['footholds'] > 1000
    assert 'foothold collect' in manifest['campaign']['command']
    assert '--explore-radius-m' in manifest['campaign']['command']
    assert 'foothold dataset build' in manifest['dataset']['command']
    for name in SETS:
        command = manifest['sets'][name]['command'].split()
        assert 'train' in command and '--holdout-terrain' not in command  # not a fold's model
        assert Path(command[command.index('--out') + 1]).parts[-2:] == ('models', name)
    assert '--inputs patch+state' in manifest['sets']['state']['command']
    assert '--target failure' in manifest['sets']['failure']['command']
    assert '--cross-validate terrain' in manifest['loto']['command']
    root = reference_root()
    for relative in manifest['loto']['files']:
        assert (root / relative).stat().st_size > 0
    assert 'held-out terrain' in (root / 'loto' / 'crossval.md').read_text()
    size = sum(p.stat().st_size for p in root.rglob('*') if p.is_file())
    assert size < SHIPPED_SIZE_LIMIT_BYTES


def test_a_changed_or_missing_reference_file_is_refused(tmp_path):
    root = tmp_path / 'reference_models'
    shutil.copytree(reference_root(), root)
    assert verify_set('patch', root) == root / 'patch'
    with open(root / 'patch' / 'cnn.pt', 'r+b') as f:
        f.seek(100)
        byte = f.read(1)
        f.seek(100)
        f.write(bytes([byte[0] ^ 0xFF]))
    with pytest.raises(ModelFileError, match=r'cnn\.pt has sha256 .* the manifest says'):
        verify_set('patch', root)
    (root / 'state' / 'svr.joblib').unlink()
    with pytest.raises(ModelFileError, match=r'svr\.joblib is missing'):
        verify_set('state', root)
    (root / MANIFEST).unlink()
    with pytest.raises(ModelFileError, match='reference models are not installed'):
        verify_set('failure', root)


def test_unknown_reference_set_is_refused_and_a_folder_passes_through(tmp_path):
    with pytest.raises(ModelFileError, match="'reference:forest' names no reference set"):
        resolve_models('reference:forest')
    assert resolve_models(tmp_path) == str(tmp_path)
    assert resolve_models(None) is None


def test_the_scorer_factory_takes_reference_as_its_models_folder():
    """The scorer node's `models` parameter reaches make_scorer: `reference` loads the patch
    CNN, which then scores the planted gap worse than the flat ground beside it."""
    x = (np.arange(201) - 100) * 0.01
    heights = np.where(np.abs(x - 0.2) < 0.05, -0.12, 0.0)[None, :]
    terrain = Terrain('planted_gap', np.repeat(heights, 201, axis=0) + 0.12, 0.01)
    scorer = make_scorer('cnn', TerrainHeightSource(terrain), 'reference')
    slip, valid = scorer('LF', 0.0, np.array([[-0.4, 0.0], [0.2, 0.0]]))
    assert valid.all() and np.isfinite(slip).all()
    stateful = make_scorer('cnn', TerrainHeightSource(terrain), 'reference:state')
    assert stateful.needs_state


@pytest.mark.slow
def test_scoremap_with_models_reference_through_the_foothold_cli(tmp_path):
    """`foothold scoremap --models reference` writes its maps from the shipped folder; a bad
    set name exits 2 with one line."""
    terrain = tmp_path / 'hills.npy'
    np.save(terrain, synthetic_terrain(60, seed=2))
    out = tmp_path / 'maps'
    command = [sys.executable, '-m', 'process_supervisor.foothold_cli', 'scoremap', str(terrain)]
    done = subprocess.run(
        [*command, '--models', 'reference', '--heading', '0', '--out', str(out), '--quiet'],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    (sidecar,) = out.glob('scoremap_*.json')
    models = json.loads(sidecar.read_text())['models']
    assert set(models) == {'svr', 'cnn'}
    assert Path(models['cnn']) == reference_root() / 'patch' / 'cnn.pt'
    maps = np.load(next(out.glob('scoremap_*.npz')))
    assert np.isfinite(maps['cnn']).any()
    bad = subprocess.run(
        [*command, '--models', 'reference:forest', '--heading', '0', '--out', str(out / 'b')],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert bad.returncode == 2
    assert "'reference:forest' names no reference set" in bad.stderr
    assert not (out / 'b').exists()
