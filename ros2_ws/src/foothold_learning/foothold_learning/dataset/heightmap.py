"""Dataset patches of a terrain object, through the patch contract (foothold_learning.contract).

The geometry, sampling, edge handling and normaliser are the contract's; this module only
unpacks a terrain (heights_m, resolution_m) and a DatasetConfig.
"""

from __future__ import annotations

import numpy as np

from foothold_learning import contract
from foothold_learning.dataset.build_config import DatasetConfig


def extract_patches(
    terrain: object, touchdown_xy: np.ndarray, yaw_rad: np.ndarray, config: DatasetConfig
) -> np.ndarray:
    """Raw height patches (N, S, S) float32 in metres (contract.patches_for_points)."""
    return dataset_patches(terrain, touchdown_xy, yaw_rad, config).heightmap_raw_m


def dataset_patches(
    terrain: object, centres_xy: np.ndarray, yaw_rad: np.ndarray, config: DatasetConfig
) -> contract.FootholdPatches:
    """Normalised and raw patches, as stored, at world (x, y) centres and body yaws."""
    return contract.patches_for_points(
        terrain.heights_m,
        np.asarray(centres_xy, dtype=np.float64).reshape(-1, 2),
        np.asarray(yaw_rad, dtype=np.float64).reshape(-1),
        float(terrain.resolution_m),
        config.heightmap_scale_m,
        config.patch_size_px,
        config.patch_pitch_m,
    )


def normalise_patches(raw_m: np.ndarray, config: DatasetConfig) -> np.ndarray:
    """The contract's normaliser with the dataset's scale."""
    return contract.normalise_patches(raw_m, config.heightmap_scale_m)


def path_in_patch_px(
    path_xy: np.ndarray, touchdown_xy: np.ndarray, yaw_rad: float, config: DatasetConfig
) -> tuple[np.ndarray, np.ndarray]:
    """(row, col) patch coordinates of world points, for drawing a foot path on a patch."""
    return contract.path_in_patch_px(
        path_xy, touchdown_xy, yaw_rad, config.patch_size_px, config.patch_pitch_m
    )
