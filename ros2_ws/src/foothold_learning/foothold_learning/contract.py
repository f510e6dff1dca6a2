"""The patch-and-label contract: the one definition of a foothold's patch and of its slip label.

Every producer and consumer of patches and labels uses this module: the dataset builder, the
score maps, the benches, data loading and any planner that scores candidate footholds.

Patch geometry (thesis 2.2.2, 3.1.6): the thesis extracts 40 x 40 px around the foothold,
rotates it into the walking direction and crops the central 20 x 20. Sampling the terrain
bilinearly at the rotated positions of the central 20 x 20 is the same recipe in one
interpolation, with the foothold exactly at the centre pixel:

- `patch[row, col]` lies `(col - c) * pitch` metres forward (heading direction) and
  `(row - c) * pitch` metres to the left of the centre point, c = CENTRE_PX = 10;
- heading: radians about world +z, 0 = walking along world +x, pi/2 = along +y;
- terrain pixels: `heights[row, col]` is the height at x = (col - (W - 1) / 2) * resolution,
  y = (row - (H - 1) / 2) * resolution (foothold_sim.terrain; the centre is the world origin);
- edges: EDGE_NEAREST (the dataset's) gives points beyond the terrain the edge height;
  EDGE_NAN (the score maps') gives them NaN, so an incomplete patch is never scored.

Normaliser: X = 0.5 * (h - h[c, c]) / HEIGHTMAP_SCALE_M + 0.5 (docs/architecture.md).

Label: a stance is loaded from its first to its last sample whose contact force is at least
LOADED_CONTACT_FORCE_N (lighter touches are a swinging foot brushing a step face); the slip is
the displacement of a tracked point between those two samples. Slip above
HEAVY_SLIP_BOUNDARY_M is heavy slip (thesis 4.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import map_coordinates

# The label's thresholds are defined once in the interfaces package (the recorder reads them
# too, and may not import this downstream package).
from foothold_msgs_py.slip_label import HEAVY_SLIP_BOUNDARY_M, LOADED_CONTACT_FORCE_N

EXTRACT_SIZE_PX = 40  # thesis 3.1.6: extracted before the rotation
PATCH_SIZE_PX = 20  # thesis 3.1.6: cropped after the rotation
CENTRE_PX = PATCH_SIZE_PX // 2  # index of the foothold pixel: patch[10, 10]
PIXEL_PITCH_M = 0.01  # thesis 2.1.1: 1 px = 1 cm, patch pixels = terrain pixels
HEIGHTMAP_SCALE_M = 0.06  # thesis 2.1.1: 6 cm full height range of the normaliser
INTERPOLATION_ORDER = 1  # bilinear
EDGE_NEAREST = 'nearest'  # beyond the terrain: the edge height (dataset patches)
EDGE_NAN = 'nan'  # beyond the terrain: NaN (score maps never score an incomplete patch)
EDGE_MODES = (EDGE_NEAREST, EDGE_NAN)
# Bit i of a dataset row's filter_flags is FILTER_NAMES[i] (thesis 2.2.1; order fixed).
FILTER_NAMES = ('first_last', 'short_run', 'after_slip', 'short_touchdown')


# --------------------------------------------------------------------------------------------
# Patch geometry


def patch_offsets_px(size_px: int = PATCH_SIZE_PX) -> tuple[np.ndarray, np.ndarray]:
    """(forward, left) offsets in patch pixels of every patch pixel from the centre, (S, S)."""
    index = np.arange(size_px, dtype=np.float64) - size_px // 2
    left, forward = np.meshgrid(index, index, indexing='ij')
    return forward, left


def world_to_pixel(
    shape: tuple[int, int], resolution_m: float, x_m: np.ndarray, y_m: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Fractional terrain (row, col) of world points (the terrain centre is the origin)."""
    row = np.asarray(y_m, dtype=np.float64) / resolution_m + (shape[0] - 1) / 2.0
    col = np.asarray(x_m, dtype=np.float64) / resolution_m + (shape[1] - 1) / 2.0
    return row, col


def patch_pixel_coords(
    centres_rc: np.ndarray,
    heading_rad: np.ndarray | float,
    size_px: int = PATCH_SIZE_PX,
    pitch_px: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Fractional terrain (row, col), each (N, S, S), of every pixel of N patches.

    `centres_rc` (N, 2) are terrain (row, col) of the patch centres; `heading_rad` is one
    heading or one per patch; `pitch_px` is the patch pixel pitch in terrain pixels.
    """
    centres = np.asarray(centres_rc, dtype=np.float64).reshape(-1, 2)
    heading = np.broadcast_to(np.asarray(heading_rad, dtype=np.float64), centres.shape[:1])
    forward, left = patch_offsets_px(size_px)
    forward, left = forward * pitch_px, left * pitch_px
    cos, sin = np.cos(heading)[:, None, None], np.sin(heading)[:, None, None]
    rows = centres[:, 0, None, None] + forward * sin + left * cos
    cols = centres[:, 1, None, None] + forward * cos - left * sin
    return rows, cols


def sample_heights(
    heights_m: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    edge: str = EDGE_NEAREST,
    dtype: type = np.float32,
) -> np.ndarray:
    """Bilinear heights at fractional (row, col), with the contract's edge handling."""
    if edge not in EDGE_MODES:
        raise ValueError(f'edge must be one of {EDGE_MODES}, got {edge!r}')
    heights = np.asarray(heights_m, dtype=dtype)
    coords = np.stack(
        np.broadcast_arrays(np.asarray(rows, dtype=np.float64), np.asarray(cols, dtype=np.float64))
    )
    if edge == EDGE_NEAREST:
        return map_coordinates(
            heights,
            coords,
            order=INTERPOLATION_ORDER,
            mode='nearest',
            prefilter=False,
            output=dtype,
        )
    return map_coordinates(
        heights,
        coords,
        order=INTERPOLATION_ORDER,
        mode='constant',
        cval=np.nan,
        prefilter=False,
        output=dtype,
    )


def extract_patches_rc(
    heights_m: np.ndarray,
    centres_rc: np.ndarray,
    heading_rad: np.ndarray | float,
    size_px: int = PATCH_SIZE_PX,
    pitch_px: float = 1.0,
    edge: str = EDGE_NEAREST,
    dtype: type = np.float32,
) -> np.ndarray:
    """Raw height patches (N, S, S) in metres at terrain (row, col) centres."""
    n = np.asarray(centres_rc).reshape(-1, 2).shape[0]
    if n == 0:
        return np.zeros((0, size_px, size_px), dtype=dtype)
    rows, cols = patch_pixel_coords(centres_rc, heading_rad, size_px, pitch_px)
    return sample_heights(heights_m, rows, cols, edge, dtype)


def extract_patches(
    heights_m: np.ndarray,
    resolution_m: float,
    centres_xy_m: np.ndarray,
    heading_rad: np.ndarray | float,
    size_px: int = PATCH_SIZE_PX,
    pitch_m: float = PIXEL_PITCH_M,
    edge: str = EDGE_NEAREST,
    dtype: type = np.float32,
) -> np.ndarray:
    """Raw height patches (N, S, S) in metres at world (x, y) centres (the dataset's recipe)."""
    heights = np.asarray(heights_m)
    centres = np.asarray(centres_xy_m, dtype=np.float64).reshape(-1, 2)
    row, col = world_to_pixel(heights.shape, resolution_m, centres[:, 0], centres[:, 1])
    return extract_patches_rc(
        heights,
        np.stack([row, col], axis=1),
        heading_rad,
        size_px,
        pitch_m / resolution_m,
        edge,
        dtype,
    )


def normalise_patches(raw_m: np.ndarray, scale_m: float = HEIGHTMAP_SCALE_M) -> np.ndarray:
    """X = 0.5 * (h - h[c, c]) / scale_m + 0.5, float32, for patches (..., S, S)."""
    raw = np.asarray(raw_m, dtype=np.float64)
    c = raw.shape[-1] // 2
    centre = raw[..., c : c + 1, c : c + 1]
    return (0.5 * (raw - centre) / scale_m + 0.5).astype(np.float32)


def patch_inside(
    shape: tuple[int, int],
    resolution_m: float,
    centres_xy_m: np.ndarray,
    heading_rad: np.ndarray | float,
    size_px: int = PATCH_SIZE_PX,
    pitch_m: float = PIXEL_PITCH_M,
) -> np.ndarray:
    """(N,) True where every pixel of the patch lies on the terrain (no edge fill needed)."""
    centres = np.asarray(centres_xy_m, dtype=np.float64).reshape(-1, 2)
    if centres.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    row, col = world_to_pixel(shape, resolution_m, centres[:, 0], centres[:, 1])
    rows, cols = patch_pixel_coords(
        np.stack([row, col], axis=1), heading_rad, size_px, pitch_m / resolution_m
    )
    inside = (rows >= 0) & (rows <= shape[0] - 1) & (cols >= 0) & (cols <= shape[1] - 1)
    return inside.reshape(inside.shape[0], -1).all(axis=1)


@dataclass(frozen=True)
class FootholdPatches:
    """Patches of N candidate footholds, as the dataset stores them."""

    heightmap: np.ndarray  # (N, S, S) float32, normalised: the models' input
    heightmap_raw_m: np.ndarray  # (N, S, S) float32, metres
    inside: np.ndarray  # (N,) bool, False where the patch needed the edge fill


def patches_for_points(
    heights_m: np.ndarray,
    centres_xy_m: np.ndarray,
    heading_rad: np.ndarray | float,
    resolution_m: float = PIXEL_PITCH_M,
    scale_m: float = HEIGHTMAP_SCALE_M,
    size_px: int = PATCH_SIZE_PX,
    pitch_m: float = PIXEL_PITCH_M,
) -> FootholdPatches:
    """Patches for foot-centre points (world x, y; (N, 2)) and a heading (one or (N,)).

    Exactly what `foothold dataset build` stores for a foothold at those points and that
    body yaw: the builder calls this function. A planner scores candidates with it.
    """
    raw = extract_patches(
        heights_m,
        resolution_m,
        centres_xy_m,
        heading_rad,
        size_px,
        pitch_m,
        EDGE_NEAREST,
        np.float32,
    )
    inside = patch_inside(
        np.shape(heights_m), resolution_m, centres_xy_m, heading_rad, size_px, pitch_m
    )
    return FootholdPatches(normalise_patches(raw, scale_m), raw, inside)


def path_in_patch_px(
    path_xy: np.ndarray,
    centre_xy: np.ndarray,
    heading_rad: float,
    size_px: int = PATCH_SIZE_PX,
    pitch_m: float = PIXEL_PITCH_M,
) -> tuple[np.ndarray, np.ndarray]:
    """(row, col) patch coordinates of world points, for drawing a foot path on a patch."""
    d = np.asarray(path_xy, dtype=np.float64) - np.asarray(centre_xy, dtype=np.float64)
    cos, sin = np.cos(heading_rad), np.sin(heading_rad)
    forward = d[:, 0] * cos + d[:, 1] * sin
    left = -d[:, 0] * sin + d[:, 1] * cos
    c = size_px // 2
    return c + left / pitch_m, c + forward / pitch_m


# --------------------------------------------------------------------------------------------
# Label


def loaded_bounds(
    forces_n: np.ndarray,
    starts: np.ndarray,
    lengths: np.ndarray,
    threshold_n: float = LOADED_CONTACT_FORCE_N,
) -> tuple[np.ndarray, np.ndarray]:
    """First and last sample index of each stance whose contact force >= threshold_n.

    Stances are the rows starts[i]:starts[i] + lengths[i] of forces_n (K, 3). A stance with no
    such sample keeps its first and last samples (nothing better is known).
    """
    first, last = starts.copy(), starts + np.maximum(lengths, 1) - 1
    has = lengths > 0
    if not has.any():
        return first, last
    index = np.arange(forces_n.shape[0])
    loaded = np.linalg.norm(forces_n, axis=1) >= threshold_n
    big = forces_n.shape[0]
    first_loaded = np.minimum.reduceat(np.where(loaded, index, big), starts[has])
    last_loaded = np.maximum.reduceat(np.where(loaded, index, -1), starts[has])
    found = last_loaded >= 0
    sel = np.flatnonzero(has)[found]
    first[sel], last[sel] = first_loaded[found], last_loaded[found]
    return first, last


def slip_between(positions_m: np.ndarray, first: np.ndarray, last: np.ndarray) -> np.ndarray:
    """|positions[last] - positions[first]| per stance (m); NaN rows stay NaN."""
    return np.linalg.norm(positions_m[last] - positions_m[first], axis=1)


def is_heavy_slip(slip_m: np.ndarray, boundary_m: float = HEAVY_SLIP_BOUNDARY_M) -> np.ndarray:
    """True where a slip is heavy (strictly above the boundary)."""
    return np.asarray(slip_m) > boundary_m


def heavy_slip_rate(slip_m: np.ndarray, boundary_m: float = HEAVY_SLIP_BOUNDARY_M) -> float:
    """Fraction of finite slips that are heavy (NaN for no finite slip)."""
    slip = np.asarray(slip_m, dtype=np.float64)
    slip = slip[np.isfinite(slip)]
    return float(np.mean(is_heavy_slip(slip, boundary_m))) if slip.size else float('nan')
