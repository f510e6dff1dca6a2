"""The five hand-made SVR features of thesis 4.2.1, per patch and as sliding-window maps.

Features are computed on the patch in metres (`heightmap_raw_m`). All five are invariant to a
constant height offset, so they equal the features of the normalised patch times
2 * heightmap_scale_m; metres keep them readable. Definitions (patch centre = pixel [10, 10],
the touchdown point of the contract; standard deviations are population ones, ddof=0):

- std_r2_m: std of the pixels within 2 px (Euclidean, inclusive) of the centre (13 px)
- std_r4_m: std of the pixels within 4 px of the centre (49 px)
- std_patch_m: std over the whole 20x20 patch
- range_patch_m: max - min height in the patch
- max_minus_center_m: max height in the patch - height at the centre
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from foothold_learning.dataset.reader import CENTER_PX, PATCH_SIZE_PX

STD_RADII_PX = (2, 4)  # thesis 4.2.1 (after Hoepflinger 2013)
FEATURE_NAMES = ('std_r2_m', 'std_r4_m', 'std_patch_m', 'range_patch_m', 'max_minus_center_m')
FEATURE_DEFINITION = __doc__


def disk_offsets(radius_px: int) -> np.ndarray:
    """Boolean (2r+1, 2r+1) disk: pixels whose centre lies within radius_px of the middle."""
    offsets = np.arange(-radius_px, radius_px + 1)
    return offsets[:, None] ** 2 + offsets[None, :] ** 2 <= radius_px**2


def disk_mask(radius_px: int) -> np.ndarray:
    """Boolean 20x20 mask of the disk around the patch centre pixel [10, 10]."""
    mask = np.zeros((PATCH_SIZE_PX, PATCH_SIZE_PX), dtype=bool)
    disk = disk_offsets(radius_px)
    lo = CENTER_PX - radius_px
    mask[lo : lo + disk.shape[0], lo : lo + disk.shape[1]] = disk
    return mask


def patch_features(patches_m: np.ndarray) -> np.ndarray:
    """(N, 20, 20) patches in metres -> (N, 5) float64 features in metres, vectorised."""
    patches = np.asarray(patches_m, dtype=np.float64)
    if patches.ndim == 2:
        patches = patches[None]
    flat = patches.reshape(patches.shape[0], -1)
    columns = [patches[:, disk_mask(r)].std(axis=1) for r in STD_RADII_PX]
    highest = flat.max(axis=1)
    columns += [
        flat.std(axis=1),
        highest - flat.min(axis=1),
        highest - patches[:, CENTER_PX, CENTER_PX],
    ]
    return np.stack(columns, axis=1)


def _window_std(heights: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Std of the heights under a normalised weight window centred on each pixel."""
    mean = ndimage.correlate(heights, weights, mode='constant', cval=0.0)
    mean_sq = ndimage.correlate(heights * heights, weights, mode='constant', cval=0.0)
    return np.sqrt(np.maximum(mean_sq - mean * mean, 0.0))


def map_features(heights_m: np.ndarray) -> np.ndarray:
    """(H, W) map in metres -> (H, W, 5) features of the 20x20 patch centred at each pixel.

    The patch of pixel (i, j) is heights[i-10:i+10, j-10:j+10], so its centre [10, 10] is
    (i, j), exactly as patch_features sees it. Pixels whose patch leaves the map or touches a
    NaN get NaN. Float64 sliding-window sums (scipy.ndimage), no loop over pixels.
    """
    heights = np.asarray(heights_m, dtype=np.float64)
    finite = np.isfinite(heights)
    if not finite.any():
        return np.full(heights.shape + (len(FEATURE_NAMES),), np.nan)
    # Offsets do not change any feature; removing one keeps E[h^2] - E[h]^2 accurate.
    work = np.where(finite, heights - np.median(heights[finite]), 0.0)
    out = np.empty(heights.shape + (len(FEATURE_NAMES),))
    for k, radius in enumerate(STD_RADII_PX):
        disk = disk_offsets(radius).astype(np.float64)
        out[..., k] = _window_std(work, disk / disk.sum())
    size = PATCH_SIZE_PX  # even size: scipy centres the window at size // 2 = CENTER_PX
    mean = ndimage.uniform_filter(work, size=size, mode='constant', cval=0.0)
    mean_sq = ndimage.uniform_filter(work * work, size=size, mode='constant', cval=0.0)
    out[..., 2] = np.sqrt(np.maximum(mean_sq - mean * mean, 0.0))
    highest = ndimage.maximum_filter(work, size=size, mode='nearest')
    out[..., 3] = highest - ndimage.minimum_filter(work, size=size, mode='nearest')
    out[..., 4] = highest - work
    valid = ndimage.minimum_filter(
        finite.astype(np.uint8), size=size, mode='constant', cval=0
    ).astype(bool)
    out[~valid] = np.nan
    return out
