"""The auxiliary slip-direction output of the CNN: learnt on heavy slips, saved, compared."""

from __future__ import annotations

import foothold_testing.learning_campaign  # noqa: F401 (sets the OMP env before torch)

# isort: split
import numpy as np
import pytest

from foothold_learning.contract import HEAVY_SLIP_BOUNDARY_M
from foothold_learning.dataset.reader import load_dataset
from foothold_learning.errors import DatasetError
from foothold_learning.evaluation.crossval import CrossValConfig, cross_validate_terrain
from foothold_learning.models.cnn import CnnConfig, load_cnn, predict_direction, predict_patches
from foothold_learning.models.cnn_training import CnnTrainConfig
from foothold_learning.models.splits import SplitConfig
from foothold_learning.models.train_command import train
from foothold_testing.synthetic_datasets import SyntheticConfig, write_synthetic

# with_state also plants the direction: heavy slips go backwards (pi), the rest anywhere
DATA = SyntheticConfig(n_terrains=3, runs_per_terrain=6, seed=21, with_state=True)


def test_the_direction_output_learns_where_heavy_slips_go(tmp_path):
    path = write_synthetic(tmp_path / 'd.h5', DATA)
    train_config = CnnTrainConfig(epochs=8, seed=0, direction_weight=0.5)
    meta = train(
        path,
        'cnn',
        tmp_path / 'm',
        SplitConfig(seed=0),
        cnn_config=CnnConfig(fc_sizes=(64, 32)),
        cnn_train=train_config,
        progress=False,
    )
    assert 'slip_direction_output' in meta and meta['train_config']['direction_weight'] == 0.5
    dataset = load_dataset(path)
    model, _ = load_cnn(tmp_path / 'm')
    rows = np.load(tmp_path / 'm' / 'cnn_split.npz')['natural_test']
    heavy = rows[dataset.slip_m[rows] > HEAVY_SLIP_BOUNDARY_M]
    predicted = predict_direction(model, dataset.heightmap[heavy])
    # the circular mean of the predicted directions points backwards
    mean = np.angle(np.mean(np.exp(1j * predicted)))
    assert abs(abs(mean) - np.pi) < 0.5, mean
    assert np.isfinite(predict_patches(model, dataset.heightmap[rows])).all()


def test_a_dataset_without_directions_is_refused(tmp_path):
    path = write_synthetic(tmp_path / 'd.h5', SyntheticConfig(n_terrains=1, runs_per_terrain=4))
    with pytest.raises(DatasetError, match='no slip_direction_body_rad'):
        train(
            path,
            'cnn',
            tmp_path / 'm',
            SplitConfig(),
            cnn_train=CnnTrainConfig(epochs=1, direction_weight=1.0),
            progress=False,
        )


@pytest.mark.slow
def test_the_direction_arm_is_compared_with_the_pooled_cnn(tmp_path):
    path = write_synthetic(tmp_path / 'd.h5', DATA)
    config = CrossValConfig(
        split=SplitConfig(seed=0),
        cnn_variants=('thesis',),
        cnn_train=CnnTrainConfig(epochs=2, seed=0),
        arms=('direction',),
        n_bootstrap=100,
    )
    result = cross_validate_terrain(path, tmp_path / 'cv', config, progress=False)
    assert result['models'] == ['svr', 'cnn_thesis', 'cnn_thesis+direction']
    pairs = {(c['a'], c['b']) for c in result['comparisons']}
    assert ('cnn_thesis+direction', 'cnn_thesis') in pairs
