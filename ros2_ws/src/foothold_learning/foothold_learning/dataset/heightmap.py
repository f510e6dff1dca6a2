"""Heightmap patches around touchdown points, turned into the walking direction (thesis 2.2.2).

Patch convention: `patch[row, col]` lies `(col - c) * pitch` metres forward (body x at the
touchdown yaw) and `(row - c) * pitch` metres to the left (body y) of the touchdown point,
c = patch_size // 2, so `patch[c, c]` is the touchdown point, +column is forward and +row is
left; `imshow(patch, origin='lower')` shows it as seen from above, walking to the right.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import map_coordinates

from foothold_learning.dataset.config import DatasetConfig


def patch_offsets_m(config: DatasetConfig) -> tuple[np.ndarray, np.ndarray]:
    """(forward, left) offsets in metres of every cropped-patch pixel from the touchdown."""
    index = (np.arange(config.patch_size_px) - config.centre_px) * config.patch_pitch_m
    left, forward = np.meshgrid(index, index, indexing='ij')
    return forward, left


def patch_world_xy(touchdown_xy: np.ndarray, yaw_rad: np.ndarray,
                   config: DatasetConfig) -> tuple[np.ndarray, np.ndarray]:
    """World (x, y) of every patch pixel, each (N, S, S), for N touchdowns and yaws."""
    forward, left = patch_offsets_m(config)
    cos = np.cos(yaw_rad)[:, None, None]
    sin = np.sin(yaw_rad)[:, None, None]
    x = touchdown_xy[:, 0, None, None] + forward * cos - left * sin
    y = touchdown_xy[:, 1, None, None] + forward * sin + left * cos
    return x, y


def extract_patches(terrain: object, touchdown_xy: np.ndarray, yaw_rad: np.ndarray,
                    config: DatasetConfig) -> np.ndarray:
    """Raw height patches (N, S, S) float32 in metres, bilinear, one call for all N.

    Sampling the terrain at the rotated pixel positions of the central S x S is the thesis's
    "extract 40 x 40, rotate by the yaw, crop 20 x 20" done with a single interpolation and
    with the touchdown point exactly at the centre pixel. Points beyond the terrain edge take
    the edge height.
    """
    touchdown_xy = np.asarray(touchdown_xy, dtype=np.float64).reshape(-1, 2)
    yaw_rad = np.asarray(yaw_rad, dtype=np.float64).reshape(-1)
    size = config.patch_size_px
    if touchdown_xy.shape[0] == 0:
        return np.zeros((0, size, size), dtype=np.float32)
    x, y = patch_world_xy(touchdown_xy, yaw_rad, config)
    row, col = terrain.world_to_pixel(x.ravel(), y.ravel())
    heights = np.asarray(terrain.heights_m, dtype=np.float32)
    values = map_coordinates(heights, np.stack([row, col]), order=1, mode='nearest',
                             prefilter=False, output=np.float32)
    return values.reshape(-1, size, size)


def normalise_patches(raw_m: np.ndarray, config: DatasetConfig) -> np.ndarray:
    """X = 0.5 * (h - h[c, c]) / heightmap_scale_m + 0.5 (docs/architecture.md), float32."""
    c = config.centre_px
    centre = raw_m[:, c:c + 1, c:c + 1]
    return (0.5 * (raw_m - centre) / np.float32(config.heightmap_scale_m)
            + np.float32(0.5)).astype(np.float32)


def path_in_patch_px(path_xy: np.ndarray, touchdown_xy: np.ndarray, yaw_rad: float,
                     config: DatasetConfig) -> tuple[np.ndarray, np.ndarray]:
    """(row, col) patch coordinates of world points, for drawing a foot path on a patch."""
    d = np.asarray(path_xy, dtype=np.float64) - np.asarray(touchdown_xy, dtype=np.float64)
    cos, sin = np.cos(yaw_rad), np.sin(yaw_rad)
    forward = d[:, 0] * cos + d[:, 1] * sin
    left = -d[:, 0] * sin + d[:, 1] * cos
    c = config.centre_px
    return c + left / config.patch_pitch_m, c + forward / config.patch_pitch_m
