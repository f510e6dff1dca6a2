"""Heightmap patches: orientation into the walking direction, centring, normalisation."""

from __future__ import annotations

import numpy as np
import pytest

from foothold_learning.dataset.build_config import DatasetConfig
from foothold_learning.dataset.features import quaternion_yaw
from foothold_learning.dataset.heightmap import (
    extract_patches,
    normalise_patches,
    path_in_patch_px,
)
from foothold_sim.terrain import Terrain

CONFIG = DatasetConfig()
RES_M = 0.01
SIZE_PX = 101  # world x, y in [-0.5, 0.5] m


def _terrain(heights: np.ndarray) -> Terrain:
    return Terrain(terrain_id='test', heights_m=heights.astype(np.float32), resolution_m=RES_M)


def _posts(points_xy_m: list[tuple[float, float]], height_m: float = 0.05) -> Terrain:
    """Flat terrain with one-pixel posts at the given world points."""
    heights = np.zeros((SIZE_PX, SIZE_PX), dtype=np.float32)
    terrain = _terrain(heights)
    for x, y in points_xy_m:
        row, col = terrain.world_to_pixel(x, y)
        heights[int(round(float(row))), int(round(float(col)))] = height_m
    return _terrain(heights)


def test_yaw_zero_forward_is_plus_column_and_left_is_plus_row() -> None:
    # Posts 5 cm ahead (+x) and 3 cm to the left (+y) of the touchdown point (0.1, -0.2).
    terrain = _posts([(0.15, -0.2), (0.1, -0.17)])
    patch = extract_patches(terrain, np.array([[0.1, -0.2]]), np.array([0.0]), CONFIG)[0]
    assert patch.shape == (20, 20)
    assert patch[10, 15] == pytest.approx(0.05) and patch[13, 10] == pytest.approx(0.05)
    assert np.count_nonzero(patch) == 2


def test_yaw_ninety_degrees_turns_the_patch() -> None:
    # Walking along +y: ahead is +y, left is -x.
    terrain = _posts([(0.0, 0.05), (-0.03, 0.0)])
    patch = extract_patches(terrain, np.array([[0.0, 0.0]]), np.array([np.pi / 2]), CONFIG)[0]
    assert patch[10, 15] == pytest.approx(0.05)  # 5 cm ahead
    assert patch[13, 10] == pytest.approx(0.05)  # 3 cm left
    assert np.count_nonzero(patch > 1e-6) == 2


def test_rotation_of_a_linear_ramp_is_exact_for_any_yaw() -> None:
    x = (np.arange(SIZE_PX) - (SIZE_PX - 1) / 2) * RES_M
    heights = 0.03 + 0.02 * x[None, :] + 0.01 * x[:, None]  # h = 0.03 + 0.02 x + 0.01 y
    terrain = _terrain(heights)
    yaw = np.array([0.0, 0.7, 2.5, -1.9])
    centre = np.array([[0.05, -0.02]] * 4)
    patches = extract_patches(terrain, centre, yaw, CONFIG)
    forward_gradient = 0.02 * np.cos(yaw) + 0.01 * np.sin(yaw)  # dh per m forward
    left_gradient = -0.02 * np.sin(yaw) + 0.01 * np.cos(yaw)  # dh per m to the left
    rows, cols = np.mgrid[0:20, 0:20]
    expected = (
        0.03
        + 0.02 * 0.05
        + 0.01 * -0.02
        + forward_gradient[:, None, None] * (cols - 10) * RES_M
        + left_gradient[:, None, None] * (rows - 10) * RES_M
    )
    np.testing.assert_allclose(patches, expected, atol=2e-6)


def test_many_footholds_in_one_call_match_single_calls() -> None:
    rng = np.random.default_rng(3)
    terrain = _terrain(rng.uniform(0, 0.06, (SIZE_PX, SIZE_PX)))
    xy = rng.uniform(-0.3, 0.3, (50, 2))
    yaw = rng.uniform(-np.pi, np.pi, 50)
    together = extract_patches(terrain, xy, yaw, CONFIG)
    one_by_one = np.stack(
        [extract_patches(terrain, xy[i : i + 1], yaw[i : i + 1], CONFIG)[0] for i in range(50)]
    )
    np.testing.assert_array_equal(together, one_by_one)
    assert extract_patches(terrain, np.zeros((0, 2)), np.zeros(0), CONFIG).shape == (0, 20, 20)


def test_centre_pixel_is_the_touchdown_height() -> None:
    rng = np.random.default_rng(4)
    terrain = _terrain(rng.uniform(0, 0.06, (SIZE_PX, SIZE_PX)))
    xy = np.array([[0.123, -0.0456]])
    patch = extract_patches(terrain, xy, np.array([1.0]), CONFIG)[0]
    assert patch[10, 10] == pytest.approx(terrain.height_at(0.123, -0.0456), abs=1e-6)


def test_normalisation_centres_at_half_in_units_of_the_height_range() -> None:
    raw = np.zeros((1, 20, 20), dtype=np.float32)
    raw[0, 10, 10] = 0.01
    raw[0, 0, 0] = 0.07
    normalised = normalise_patches(raw, CONFIG)
    assert normalised.dtype == np.float32
    assert normalised[0, 10, 10] == 0.5
    assert normalised[0, 0, 0] == pytest.approx(0.5 + 0.5 * 0.06 / 0.06)  # 6 cm higher: 1.0
    assert normalised[0, 5, 5] == pytest.approx(0.5 - 0.5 * 0.01 / 0.06)


def test_path_in_patch_inverts_the_rotation() -> None:
    yaw = 2.0
    touchdown = np.array([0.3, 0.1])
    ahead_and_left = (
        touchdown
        + 0.04 * np.array([np.cos(yaw), np.sin(yaw)])
        + 0.02 * np.array([-np.sin(yaw), np.cos(yaw)])
    )
    row, col = path_in_patch_px(ahead_and_left[None], touchdown, yaw, CONFIG)
    assert (row[0], col[0]) == (pytest.approx(12.0), pytest.approx(14.0))


def test_quaternion_yaw() -> None:
    yaw = np.array([0.0, 0.5, -2.0, 3.0])
    q = np.column_stack([np.zeros(4), np.zeros(4), np.sin(yaw / 2), np.cos(yaw / 2)])
    np.testing.assert_allclose(quaternion_yaw(q), yaw, atol=1e-12)
