"""Score every cell of a terrain for one walking direction with the SVR and the CNN.

Patch convention: the patch contract's (foothold_learning.contract): patch[r, c] is the
terrain height at the centre + (c - 10) px along the walking direction + (r - 10) px to its
left, bilinearly interpolated; at heading 0 it is heights[row-10:row+10, col-10:col+10].
Score maps use the contract's NaN edge: a patch that leaves the terrain is not scored.

Slow reference (thesis 4.2, Fig 4.6): extract and score the patches one by one.
Fast path: resample the terrain once onto a grid aligned with the heading (same bilinear
interpolation), so every patch becomes a plain 20x20 window of that grid; the SVR features are
sliding-window filters (features.map_features), predicted in float32 blocks on one worker per
thread (maps.svr_map), and the CNN runs fully-convolutionally (cnn_map.score_map). On grid
cells both paths are equal up to float rounding (the float32 SVR map: within
svr_map.FLOAT32_ATOL_M); the grid map is then resampled (bilinear) back onto the
terrain's own cells for display.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from foothold_learning import contract
from foothold_learning.contract import HEIGHTMAP_SCALE_M as DEFAULT_HEIGHTMAP_SCALE_M
from foothold_learning.contract import PATCH_SIZE_PX
from foothold_learning.errors import TerrainInputError
from foothold_learning.maps.cnn_fully_conv import score_map
from foothold_learning.maps.svr_map import MAP_DTYPE, check_against_sklearn, predict_map
from foothold_learning.models.cnn import FootholdCnn, predict_patches
from foothold_learning.models.svr_features import map_features
from foothold_learning.runtime import warn_if_spinning

RESOLUTION_M = contract.PIXEL_PITCH_M
FULL_WEIGHT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class TerrainInput:
    """Heights [row, col] (rows +y, cols +x, centre pixel at the world origin)."""

    heights_m: np.ndarray
    terrain_id: str = 'array'
    resolution_m: float = RESOLUTION_M


def _height_array(path: Path) -> np.ndarray:
    """A .npy of finite heights in metres, (H, W); TerrainInputError saying what is wrong."""
    try:
        heights = np.load(path, allow_pickle=False).astype(np.float64)
    except (OSError, ValueError, TypeError) as err:  # missing, not .npy, pickled, text
        detail = ' '.join(str(err).split())[:160]
        raise TerrainInputError(
            f'{path} is not a .npy array of heights in metres ({detail}); save one with '
            'numpy.save, or pass a terrain .png/.json'
        ) from err
    if heights.ndim != 2:
        raise TerrainInputError(f'{path}: a terrain is a 2D height array, got {heights.shape}')
    if not np.isfinite(heights).all():
        bad = int((~np.isfinite(heights)).sum())
        raise TerrainInputError(
            f'{path} has {bad} heights that are NaN or infinite; fill them (e.g. from their '
            'neighbours) before scoring'
        )
    return heights


def as_terrain(terrain) -> TerrainInput:
    """Accept a foothold_sim Terrain, a path to one, or a plain (H, W) height array."""
    if isinstance(terrain, TerrainInput):
        return terrain
    if isinstance(terrain, (str, Path)) and Path(terrain).suffix == '.npy':
        return TerrainInput(_height_array(Path(terrain)), Path(terrain).stem)
    if isinstance(terrain, (str, Path)):
        try:
            from foothold_sim.terrain import load_terrain
        except ImportError as err:
            raise TerrainInputError(
                f'cannot load {terrain}: foothold_sim.terrain is not importable'
            ) from err
        try:
            terrain = load_terrain(terrain)
        except Exception as err:  # any loader failure -> one clear message
            raise TerrainInputError(f'cannot load terrain {terrain}: {err}') from err
    if hasattr(terrain, 'heights_m'):
        return TerrainInput(
            np.asarray(terrain.heights_m, dtype=np.float64),
            str(getattr(terrain, 'terrain_id', 'terrain')),
            float(getattr(terrain, 'resolution_m', RESOLUTION_M)),
        )
    heights = np.asarray(terrain, dtype=np.float64)
    if heights.ndim != 2:
        raise TerrainInputError(f'a terrain is a 2D height array, got shape {heights.shape}')
    return TerrainInput(heights)


@dataclass(frozen=True)
class HeadingGrid:
    """A grid aligned with the heading, same spacing as the terrain, sharing its centre."""

    heading_rad: float
    terrain_shape: tuple[int, int]
    shape: tuple[int, int]

    def to_terrain(self, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grid (row i, col j) -> fractional terrain (row, col)."""
        di = np.asarray(i, dtype=np.float64) - (self.shape[0] - 1) / 2
        dj = np.asarray(j, dtype=np.float64) - (self.shape[1] - 1) / 2
        cos, sin = np.cos(self.heading_rad), np.sin(self.heading_rad)
        return (
            (self.terrain_shape[0] - 1) / 2 + dj * sin + di * cos,
            (self.terrain_shape[1] - 1) / 2 + dj * cos - di * sin,
        )

    def from_terrain(self, row: np.ndarray, col: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Terrain (row, col) -> fractional grid (row i, col j)."""
        dr = np.asarray(row, dtype=np.float64) - (self.terrain_shape[0] - 1) / 2
        dc = np.asarray(col, dtype=np.float64) - (self.terrain_shape[1] - 1) / 2
        cos, sin = np.cos(self.heading_rad), np.sin(self.heading_rad)
        return (
            (self.shape[0] - 1) / 2 - dc * sin + dr * cos,
            (self.shape[1] - 1) / 2 + dc * cos + dr * sin,
        )


def heading_grid(terrain_shape: tuple[int, int], heading_rad: float) -> HeadingGrid:
    """The smallest heading-aligned grid covering the terrain (equal to it at heading 0)."""
    cos, sin = abs(np.cos(heading_rad)), abs(np.sin(heading_rad))
    half_rows, half_cols = (terrain_shape[0] - 1) / 2, (terrain_shape[1] - 1) / 2
    extent = (half_cols * sin + half_rows * cos, half_cols * cos + half_rows * sin)
    shape = []
    for half, size in zip(extent, terrain_shape):
        n = int(np.ceil(2 * half - 1e-9)) + 1
        shape.append(n + (n - size) % 2)  # same parity: centres coincide on cells
    return HeadingGrid(float(heading_rad), tuple(terrain_shape), tuple(shape))


def _sample(heights: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Bilinear heights at fractional (row, col); NaN outside the terrain (contract)."""
    return contract.sample_heights(heights, rows, cols, contract.EDGE_NAN, np.float64)


def rotate_terrain(heights_m: np.ndarray, grid: HeadingGrid) -> np.ndarray:
    """The terrain resampled on the heading grid (NaN where the grid leaves the terrain)."""
    i, j = np.ogrid[0 : grid.shape[0], 0 : grid.shape[1]]  # broadcast: no (H, W) index arrays
    rows, cols = grid.to_terrain(i, j)
    return _sample(np.asarray(heights_m, dtype=np.float64), rows, cols)


def extract_patches(
    heights_m: np.ndarray, centres_rc: np.ndarray, heading_rad: float
) -> np.ndarray:
    """(n, 20, 20) patches in metres at fractional terrain (row, col) centres, one heading."""
    return contract.extract_patches_rc(
        heights_m, centres_rc, heading_rad, edge=contract.EDGE_NAN, dtype=np.float64
    )


def normalise(patches_m: np.ndarray, scale_m: float = DEFAULT_HEIGHTMAP_SCALE_M) -> np.ndarray:
    """The contract's normaliser: 0.5 * (h - h[10, 10]) / scale + 0.5, float32."""
    return contract.normalise_patches(patches_m, scale_m)


def score_patches_slow(
    heights_m: np.ndarray,
    centres_rc: np.ndarray,
    heading_rad: float,
    svr=None,
    cnn: FootholdCnn | None = None,
    scale_m: float = DEFAULT_HEIGHTMAP_SCALE_M,
    progress: bool = False,
) -> dict[str, np.ndarray]:
    """Thesis-style reference: extract and score each patch on its own (NaN if incomplete)."""
    out = {
        name: np.full(len(centres_rc), np.nan)
        for name, m in (('svr', svr), ('cnn', cnn))
        if m is not None
    }
    for k in tqdm(range(len(centres_rc)), desc='slow patches', disable=not progress, leave=False):
        patch = extract_patches(heights_m, centres_rc[k : k + 1], heading_rad)
        if not np.isfinite(patch).all():
            continue
        if svr is not None:
            out['svr'][k] = svr.predict(patch)[0]
        if cnn is not None:
            out['cnn'][k] = predict_patches(cnn, normalise(patch, scale_m))[0]
    return out


def score_grid_fast(
    rotated_m: np.ndarray,
    svr=None,
    cnn: FootholdCnn | None = None,
    scale_m: float = DEFAULT_HEIGHTMAP_SCALE_M,
    progress: bool = False,
    timings: dict | None = None,
    threads: int = 2,
    svr_dtype: torch.dtype = MAP_DTYPE,
    checks: dict | None = None,
) -> dict[str, np.ndarray]:
    """Score every cell of an already heading-aligned map (see module docstring).

    The SVR runs on `threads` workers in `svr_dtype` (maps.svr_map); `checks['svr']` gets
    its max abs difference from sklearn's predict on a sample of cells (not timed).
    """
    out, timings = {}, timings if timings is not None else {}
    if svr is not None:
        started = time.perf_counter()
        features = map_features(rotated_m)
        flat = features.reshape(-1, features.shape[-1])
        timings['svr_features_s'] = time.perf_counter() - started
        with tqdm(total=flat.shape[0], desc='svr', disable=not progress, leave=False) as bar:
            scores = predict_map(svr, flat, threads, svr_dtype, progress=bar)
        timings['svr_s'] = time.perf_counter() - started
        if checks is not None:
            checks['svr'] = {'dtype': str(svr_dtype), **check_against_sklearn(svr, flat, scores)}
        out['svr'] = scores.reshape(rotated_m.shape)
    if cnn is not None:
        started = time.perf_counter()
        with tqdm(
            total=rotated_m.shape[0], desc='cnn', unit='row', disable=not progress, leave=False
        ) as bar:
            out['cnn'] = score_map(cnn, rotated_m, scale_m, progress=bar).astype(np.float64)
        timings['cnn_s'] = time.perf_counter() - started
    return out


def to_terrain_frame(grid_map: np.ndarray, grid: HeadingGrid) -> np.ndarray:
    """Resample a heading-grid map onto the terrain cells (bilinear; identity at heading 0).

    A terrain cell is NaN only if a grid cell with non-zero interpolation weight is NaN, so
    valid cells next to the NaN border are kept (plain map_coordinates would spread NaN).
    """
    rows, cols = np.ogrid[0 : grid.terrain_shape[0], 0 : grid.terrain_shape[1]]
    i, j = grid.from_terrain(rows, cols)
    finite = np.isfinite(grid_map)
    values = _sample(np.where(finite, grid_map, 0.0), i, j)
    weight = _sample(finite.astype(np.float64), i, j)
    values[~(weight > 1.0 - FULL_WEIGHT_TOLERANCE)] = np.nan
    return values


@dataclass(frozen=True)
class ScoreMaps:
    """Score maps of one terrain and heading, in the terrain's frame."""

    terrain: TerrainInput
    heading_rad: float
    scores: dict[str, np.ndarray]
    grid_scores: dict[str, np.ndarray]
    grid: HeadingGrid
    timings: dict = field(default_factory=dict)
    checks: dict = field(default_factory=dict)  # e.g. the SVR map against sklearn's predict


def score_terrain(
    terrain,
    heading_rad: float,
    svr=None,
    cnn: FootholdCnn | None = None,
    scale_m: float = DEFAULT_HEIGHTMAP_SCALE_M,
    progress: bool = False,
    threads: int = 2,
    svr_dtype: torch.dtype = MAP_DTYPE,
) -> ScoreMaps:
    """Fast path end to end: rotate once, score all grid cells, resample to terrain cells."""
    warn_if_spinning(threads)
    torch.set_num_threads(threads)
    terrain = as_terrain(terrain)
    if min(terrain.heights_m.shape) < PATCH_SIZE_PX:
        raise TerrainInputError(f'terrain {terrain.terrain_id} is smaller than one patch')
    timings = {}
    started = time.perf_counter()
    grid = heading_grid(terrain.heights_m.shape, heading_rad)
    rotated = rotate_terrain(terrain.heights_m, grid)
    timings['rotate_s'] = time.perf_counter() - started
    checks: dict = {}
    grid_scores = score_grid_fast(
        rotated, svr, cnn, scale_m, progress, timings, threads, svr_dtype, checks
    )
    started = time.perf_counter()
    scores = {name: to_terrain_frame(value, grid) for name, value in grid_scores.items()}
    timings['resample_s'] = time.perf_counter() - started
    return ScoreMaps(terrain, float(heading_rad), scores, grid_scores, grid, timings, checks)
