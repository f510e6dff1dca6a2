"""Shared fixtures of the learning tests: a planted-signal dataset and models trained on it.

Import the fixture into a test module with
`from foothold_testing.learning_campaign import campaign_fixture` (its name is `campaign`),
before torch, then `# isort: split`: importing this module prepares the OpenMP environment.
The expensive work is memoised per pytest session directory, so every module shares one dataset
and one SVR + CNN even though pytest registers the fixture once per module.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

from foothold_learning.runtime import prepare_environment

prepare_environment()  # before any test module imports torch

import pytest

from foothold_learning.models.cnn import CnnConfig
from foothold_learning.models.cnn_training import CnnTrainConfig
from foothold_learning.models.splits import SplitConfig
from foothold_learning.models.train_command import train
from foothold_testing.synthetic_datasets import SyntheticConfig, write_synthetic

# A few thousand footholds: 3 terrains x 20 runs of 6..120 footholds (thesis-like filters).
PLANTED = SyntheticConfig(n_terrains=3, runs_per_terrain=20, seed=7)
CNN_TRAIN = CnnTrainConfig(epochs=20, patience_epochs=8, seed=0)
SPLIT = SplitConfig(seed=0)


@dataclass(frozen=True)
class Campaign:
    """Paths of the shared dataset and model directory, and the models' sidecars."""

    root: Path
    dataset: Path
    models: Path
    svr_meta: dict
    cnn_meta: dict


@functools.cache
def build_campaign(root: Path) -> Campaign:
    """Write the planted dataset and train both models once per session directory."""
    root.mkdir(parents=True, exist_ok=True)
    dataset = write_synthetic(root / 'dataset.h5', PLANTED)
    models = root / 'models'
    svr_meta = train(dataset, 'svr', models, SPLIT, progress=False)
    cnn_meta = train(
        dataset, 'cnn', models, SPLIT, cnn_config=CnnConfig(), cnn_train=CNN_TRAIN, progress=False
    )
    return Campaign(root, dataset, models, svr_meta, cnn_meta)


# Robot-state models (--inputs patch+state) on a dataset whose extra slip only the state shows.
STATE_PLANTED = SyntheticConfig(n_terrains=3, runs_per_terrain=10, seed=11, with_state=True)
STATE_CNN = CnnConfig(fc_sizes=(64, 32))
STATE_CNN_TRAIN = CnnTrainConfig(epochs=12, patience_epochs=6, seed=0)


@dataclass(frozen=True)
class StateCampaign:
    """The state dataset, a folder of patch models and one of patch+state models."""

    dataset: Path
    patch_models: Path
    state_models: Path
    metas: dict  # {(inputs, model): sidecar}


@functools.cache
def build_state_campaign(root: Path) -> StateCampaign:
    """Write the state dataset and train svr + cnn with each of the two inputs once."""
    root.mkdir(parents=True, exist_ok=True)
    dataset = write_synthetic(root / 'state_dataset.h5', STATE_PLANTED)
    folders = {'patch': root / 'patch_models', 'patch+state': root / 'state_models'}
    metas = {}
    for inputs, folder in folders.items():
        metas[inputs, 'svr'] = train(dataset, 'svr', folder, SPLIT, progress=False, inputs=inputs)
        metas[inputs, 'cnn'] = train(
            dataset,
            'cnn',
            folder,
            SPLIT,
            cnn_config=STATE_CNN,
            cnn_train=STATE_CNN_TRAIN,
            progress=False,
            inputs=inputs,
        )
    return StateCampaign(dataset, folders['patch'], folders['patch+state'], metas)


@pytest.fixture(scope='session', name='state_campaign')
def state_campaign_fixture(tmp_path_factory: pytest.TempPathFactory) -> StateCampaign:
    """Patch and patch+state models trained on one robot-state dataset."""
    return build_state_campaign(tmp_path_factory.getbasetemp() / 'state_campaign')


@pytest.fixture(scope='session', name='campaign')
def campaign_fixture(tmp_path_factory: pytest.TempPathFactory) -> Campaign:
    """The shared planted-signal dataset with an SVR and a CNN trained on it."""
    return build_campaign(tmp_path_factory.getbasetemp() / 'learning_campaign')
