"""`foothold scoremap`: score a terrain for one heading, check fast against slow, write files."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from foothold_learning.artifacts import atomic_path, write_json
from foothold_learning.contract import HEIGHTMAP_SCALE_M as DEFAULT_HEIGHTMAP_SCALE_M
from foothold_learning.errors import ModelFileError, TerrainInputError
from foothold_learning.maps.map_configs import SLOW_REGION_PX, ZoomWindow
from foothold_learning.maps.svr_map import MAP_DTYPE, tolerance_m
from foothold_learning.maps.terrain_scores import as_terrain, score_patches_slow, score_terrain
from foothold_learning.maps.zoom_window import plot_scoremap_zoom
from foothold_learning.models.model_configs import TORCH_THREADS
from foothold_learning.models.model_directory import load_models
from foothold_learning.models.model_inputs import INPUTS_PATCH, INPUTS_STATE, model_inputs
from foothold_learning.reporting.figures import plot_scoremap

FAST_SLOW_ATOL_M = 1e-6  # fast and slow must agree to a micrometre of slip
PITCH_TOLERANCE = 1e-6


def _region(shape: tuple[int, int], side: int) -> tuple[slice, slice]:
    """A side x side square at the centre of a grid."""
    side = min(side, *shape)
    r0, c0 = (shape[0] - side) // 2, (shape[1] - side) // 2
    return slice(r0, r0 + side), slice(c0, c0 + side)


def _tolerance_m(model: str) -> float:
    """Fast vs slow tolerance: the SVR map is float32 (svr_map), the CNN float64-exact."""
    return max(FAST_SLOW_ATOL_M, tolerance_m(MAP_DTYPE)) if model == 'svr' else FAST_SLOW_ATOL_M


def compare_slow(maps, models, slow_region_px: int, scale_m: float) -> dict:
    """Score a central region patch by patch and compare it with the fast grid scores."""
    rows, cols = _region(maps.grid.shape, slow_region_px)
    i, j = np.mgrid[rows, cols]
    centres = np.stack(maps.grid.to_terrain(i.ravel(), j.ravel()), axis=1)
    started = time.perf_counter()
    slow = score_patches_slow(
        maps.terrain.heights_m, centres, maps.heading_rad, models.svr, models.cnn, scale_m
    )
    seconds = time.perf_counter() - started
    out = {
        'region_cells': int(centres.shape[0]),
        'slow_s': seconds,
        'slow_s_per_cell': seconds / max(centres.shape[0], 1),
    }
    for name, values in slow.items():
        fast = maps.grid_scores[name][rows, cols].ravel()
        both = np.isfinite(fast) & np.isfinite(values)
        diff = float(np.max(np.abs(fast[both] - values[both]))) if both.any() else None
        out[name] = {
            'max_abs_diff_m': diff,
            'n_compared': int(both.sum()),
            'nan_mismatch': int((np.isfinite(fast) != np.isfinite(values)).sum()),
            'allclose': bool(diff is not None and diff <= _tolerance_m(name)),
        }
    return out


def write_scoremap(
    terrain,
    models_dir: str | Path,
    heading_deg: float,
    out_dir: str | Path,
    slow_region_px: int = SLOW_REGION_PX,
    progress: bool = True,
    overwrite: bool = False,
    zoom: ZoomWindow | None = None,
    threads: int = TORCH_THREADS,
) -> dict:
    """Score with every model in models_dir; write <stem>.npz, .json and the 4-panel .png."""
    terrain = as_terrain(terrain)
    zoom = zoom or ZoomWindow()
    zoom.check(terrain.heights_m.shape, terrain.resolution_m)  # before the slow part
    models = load_models(models_dir)
    stateful = [n for n, m in models.metas().items() if model_inputs(m) == INPUTS_STATE]
    if stateful:
        raise ModelFileError(
            f'the {" and ".join(stateful)} in {models_dir} read the robot state '
            f'(--inputs {INPUTS_STATE}), which a whole map does not have; score maps with '
            f'models trained with --inputs {INPUTS_PATCH}'
        )
    meta = next(iter(models.metas().values()))['dataset']
    scale = float(meta.get('heightmap_scale_m', DEFAULT_HEIGHTMAP_SCALE_M))
    pitch = float(meta.get('pixel_pitch_m', terrain.resolution_m))
    if abs(pitch - terrain.resolution_m) > PITCH_TOLERANCE:
        raise TerrainInputError(
            f'terrain {terrain.terrain_id} has {terrain.resolution_m} m pixels but the models '
            f'learnt {pitch} m patch pixels; resample the terrain first'
        )
    heading = np.radians(heading_deg)
    maps = score_terrain(terrain, heading, models.svr, models.cnn, scale, progress, threads)
    check = compare_slow(maps, models, slow_region_px, scale) if slow_region_px else {}
    stem = f'scoremap_{terrain.terrain_id}_{heading_deg:g}deg'
    out_dir = Path(out_dir)
    with atomic_path(out_dir / f'{stem}.npz', overwrite) as tmp, open(tmp, 'wb') as stream:
        np.savez_compressed(
            stream,
            heights_m=terrain.heights_m.astype(np.float32),
            heading_rad=heading,
            resolution_m=terrain.resolution_m,
            **{k: v.astype(np.float32) for k, v in maps.scores.items()},
        )
    boundary = next(iter(models.metas().values()))['split']['config']['boundary_m']
    plot_scoremap(
        terrain.heights_m,
        maps.scores,
        out_dir / f'{stem}.png',
        f'{terrain.terrain_id}, walking direction {heading_deg:g} deg',
        terrain.resolution_m,
        centre_m=boundary,
        heading_rad=heading,
    )
    plot_scoremap_zoom(
        terrain.heights_m,
        maps.scores,
        out_dir / f'{stem}_zoom.png',
        terrain.terrain_id,
        terrain.resolution_m,
        centre_xy_m=zoom.centre_xy_m,
        half_m=zoom.size_m / 2.0,
        centre_m=boundary,
    )
    cells = int(np.prod(maps.grid.shape))
    scored = int(max(np.isfinite(v).sum() for v in maps.grid_scores.values()))
    summary = {
        'terrain_id': terrain.terrain_id,
        'heading_deg': heading_deg,
        'terrain_shape': list(terrain.heights_m.shape),
        'grid_shape': list(maps.grid.shape),
        'grid_cells': cells,
        'scored_cells': scored,
        'zoom': {'centre_xy_m': list(zoom.centre_xy_m), 'size_m': zoom.size_m},
        'timings_s': maps.timings,
        'svr_vs_sklearn': maps.checks.get('svr'),
        'slow_check': check,
        'models': {k: str(Path(models_dir) / m['file']) for k, m in models.metas().items()},
        'files': [f'{stem}.npz', f'{stem}.png', f'{stem}_zoom.png', f'{stem}.json'],
    }
    if check:
        fast_s = maps.timings.get('cnn_s', 0.0) + maps.timings.get('svr_s', 0.0)
        summary['speedup_vs_slow'] = check['slow_s_per_cell'] / max(fast_s / scored, 1e-12)
    write_json(out_dir / f'{stem}.json', summary, overwrite)
    return summary
