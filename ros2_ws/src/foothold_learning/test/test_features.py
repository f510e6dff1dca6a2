"""The five thesis features on hand-made patches with known values, and their map version."""

from __future__ import annotations

import numpy as np
import pytest

from foothold_learning.models.svr_features import (
    FEATURE_NAMES,
    disk_mask,
    map_features,
    patch_features,
)

STEP_M = 0.05


def test_disks_hold_13_and_49_pixels_around_the_centre():
    assert disk_mask(2).sum() == 13
    assert disk_mask(4).sum() == 49
    assert disk_mask(2)[10, 10] and disk_mask(2)[10, 12] and not disk_mask(2)[11, 12]


def test_flat_patch_has_all_features_zero_at_any_height():
    features = patch_features(np.full((1, 20, 20), 0.03))
    np.testing.assert_allclose(features, 0.0, atol=1e-15)


def test_raised_centre_pixel_gives_population_stds_and_zero_max_minus_centre():
    patch = np.zeros((20, 20))
    patch[10, 10] = STEP_M
    f = dict(zip(FEATURE_NAMES, patch_features(patch)[0]))
    assert f['std_r2_m'] == pytest.approx(STEP_M * np.sqrt(12) / 13)
    assert f['std_r4_m'] == pytest.approx(STEP_M * np.sqrt(48) / 49)
    assert f['std_patch_m'] == pytest.approx(STEP_M * np.sqrt(399) / 400)
    assert f['range_patch_m'] == pytest.approx(STEP_M)
    assert f['max_minus_center_m'] == pytest.approx(0.0)


def test_step_up_three_pixels_in_front_of_the_foot():
    patch = np.zeros((20, 20))
    patch[:, 13:] = STEP_M  # columns are the walking direction
    f = dict(zip(FEATURE_NAMES, patch_features(patch)[0]))
    assert f['std_r2_m'] == pytest.approx(0.0)  # the step is outside the 2 px disk
    assert f['std_r4_m'] == pytest.approx(STEP_M * np.sqrt(6 * 43) / 49)  # 6 of 49 px high
    assert f['std_patch_m'] == pytest.approx(STEP_M * np.sqrt(0.35 * 0.65))  # 140 of 400
    assert f['range_patch_m'] == pytest.approx(STEP_M)
    assert f['max_minus_center_m'] == pytest.approx(STEP_M)


def test_features_ignore_a_height_offset_so_metres_and_normalised_agree():
    rng = np.random.default_rng(0)
    raw = rng.uniform(0.0, 0.06, (5, 20, 20))
    normalised = 0.5 * (raw - raw[:, 10:11, 10:11]) / 0.06 + 0.5
    np.testing.assert_allclose(patch_features(normalised) * 0.12, patch_features(raw), atol=1e-12)


def test_map_features_equal_patch_features_of_every_window():
    rng = np.random.default_rng(1)
    heights = rng.uniform(0.0, 0.06, (45, 52))
    maps = map_features(heights)
    windows = np.stack(
        [heights[i - 10 : i + 10, j - 10 : j + 10] for i in range(10, 36) for j in range(10, 43)]
    )
    expected = patch_features(windows).reshape(26, 33, 5)
    np.testing.assert_allclose(maps[10:36, 10:43], expected, atol=1e-12)
    assert np.isnan(maps[9]).all() and np.isnan(maps[36]).all()
    assert np.isnan(maps[:, 9]).all() and np.isnan(maps[:, 43]).all()


def test_map_features_are_nan_where_the_window_touches_a_nan():
    heights = np.zeros((40, 40))
    heights[20, 20] = np.nan
    maps = map_features(heights)
    assert np.isnan(maps[11:31, 11:31]).all()  # windows rows i-10..i+9 contain row 20
    assert np.isfinite(maps[10, 10]).all() and np.isfinite(maps[10, 25]).all()
