"""Thesis CNN: shapes for both paddings, model files, fully-convolutional == per patch."""

from __future__ import annotations

from foothold_testing.learning_campaign import campaign_fixture  # noqa: F401 (fixture, OMP env)

# isort: split
import warnings

import numpy as np
import pytest
import torch

from foothold_learning.errors import ModelFileError
from foothold_learning.maps.cnn_fully_conv import score_map
from foothold_learning.maps.terrain_scores import normalise
from foothold_learning.models.cnn import (
    FootholdCnn,
    load_cnn,
    predict_patches,
    save_cnn,
    variant_name,
)
from foothold_learning.models.model_configs import CNN_VARIANTS, CnnConfig, cnn_variant
from foothold_testing.synthetic_datasets import synthetic_terrain


@pytest.mark.parametrize('padding', ['valid', 'same', 'replicate'])
def test_thesis_layers_give_one_slip_per_patch_without_warnings(padding):
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        model = FootholdCnn(CnnConfig(padding=padding), slip_mean_m=0.01, slip_std_m=0.02)
        out = model.eval()(torch.zeros(7, 20, 20))
    assert out.shape == (7,)
    assert model.conv1.kernel_size == (10, 10) and model.conv1.out_channels == 12
    assert model.conv2.kernel_size == (5, 5) and model.conv2.out_channels == 24
    assert [m.out_features for m in model.head if isinstance(m, torch.nn.Linear)] == [500, 250, 1]
    flat = model.head[0].in_features
    assert flat == (24 if padding == 'valid' else 24 * 4 * 4)


def _patches_of(heights: np.ndarray) -> np.ndarray:
    """Every complete 20x20 window (centre [10, 10]) of a map, row-major."""
    rows, cols = heights.shape
    return np.stack(
        [
            heights[i - 10 : i + 10, j - 10 : j + 10]
            for i in range(10, rows - 9)
            for j in range(10, cols - 9)
        ]
    )


@pytest.mark.parametrize(
    'config',
    [CnnConfig(), CnnConfig(batch_norm=True), CnnConfig(padding='same'), CNN_VARIANTS['modern']],
)
def test_whole_map_scores_equal_patch_by_patch_scores(config):
    torch.manual_seed(0)
    model = FootholdCnn(config, 0.02, 0.01)
    if config.batch_norm:  # make the folded BatchNorm non-trivial, negative scales included
        for norm in (model.bn1, model.bn2):
            norm.running_mean.uniform_(-0.5, 0.5)
            norm.running_var.uniform_(0.5, 2.0)
            norm.weight.data.uniform_(-1.0, 1.0)
    heights = synthetic_terrain(48, seed=2).astype(np.float64)
    expected = predict_patches(model, normalise(_patches_of(heights)))
    scores = score_map(model, heights, rows_per_chunk=7)
    np.testing.assert_allclose(scores[10:39, 10:39].ravel(), expected, atol=1e-6, rtol=0)
    assert np.isnan(scores[:10]).all() and np.isnan(scores[:, 39:]).all()


@pytest.mark.slow
def test_trained_cnn_whole_map_equals_patch_by_patch(campaign):
    model, _ = load_cnn(campaign.models)
    heights = synthetic_terrain(40, seed=4).astype(np.float64)
    expected = predict_patches(model, normalise(_patches_of(heights)))
    exact = score_map(model, heights)[10:31, 10:31].ravel()
    np.testing.assert_allclose(exact, expected, atol=1e-6, rtol=0)


def test_saved_cnn_loads_without_training_state_and_predicts_the_same(campaign, tmp_path):
    model, meta = load_cnn(campaign.models)
    assert meta['architecture']['conv1_kernel_px'] == 10
    assert meta['architecture']['fc_sizes'] == [500, 250]
    save_cnn(tmp_path, model, {'note': 'copy'})
    again, _ = load_cnn(tmp_path)
    patches = np.random.default_rng(0).uniform(0.3, 0.7, (64, 20, 20)).astype(np.float32)
    np.testing.assert_array_equal(predict_patches(again, patches), predict_patches(model, patches))
    state = torch.load(tmp_path / 'cnn.pt', weights_only=True)
    assert 'slip_mean_m' in state and not any('optim' in k for k in state)


def test_loading_a_missing_or_mismatched_cnn_says_what_is_wrong(tmp_path):
    with pytest.raises(ModelFileError, match='cnn.pt'):
        load_cnn(tmp_path)
    save_cnn(tmp_path, FootholdCnn(CnnConfig()), {})
    meta = (tmp_path / 'cnn.json').read_text().replace('"valid"', '"same"')
    (tmp_path / 'cnn.json').write_text(meta)
    with pytest.raises(ModelFileError, match='does not match'):
        load_cnn(tmp_path)


def test_variants_are_the_thesis_layers_and_a_replicate_padded_batch_norm_net():
    assert cnn_variant('thesis') == CnnConfig()
    modern = FootholdCnn(cnn_variant('modern'))
    assert isinstance(modern.pad1, torch.nn.ReplicationPad2d)
    assert isinstance(modern.bn2, torch.nn.BatchNorm2d)
    assert variant_name(CnnConfig(padding='replicate', batch_norm=True)) == 'modern'
    assert variant_name(CnnConfig(padding='same')) is None
    with pytest.raises(ValueError, match='thesis'):
        cnn_variant('resnet')
