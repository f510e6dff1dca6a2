"""Figures of a built dataset (thesis 4.1): slip histogram, footholds on terrain, patch gallery."""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np
from matplotlib.figure import Figure  # pyplot-free: renders with Agg, no display needed

from foothold_learning import contract
from foothold_learning.dataset.build_config import FILTER_NAMES, FOOT_NAMES, DatasetConfig
from foothold_learning.dataset.h5store import FOOTHOLDS, PATHS, read_columns
from foothold_learning.dataset.heightmap import path_in_patch_px
from foothold_learning.dataset.reader import TARGET_CONTACT, TARGET_FOOT, TARGETS
from foothold_learning.dataset.terrain_cache import (
    TerrainCache,
    TerrainLoader,
    default_terrain_loader,
)
from foothold_learning.errors import DatasetError

DPI = 110
HISTOGRAM_BINS = 60
MAX_POINTS_PER_TERRAIN = 20000  # scatter points drawn per terrain figure (random subset)
GALLERY_COLUMNS = 4
GALLERY_ROWS = 2
SLIP_COLOUR_PERCENTILE = 99.0  # colour scale tops out here so a few outliers do not wash it
# Grey range of the gallery: X in [0.25, 0.75] is +-3 cm around the touchdown height.
PATCH_GREY_RANGE = (0.25, 0.75)
# A patch whose heights span less than this has no step edge (the thesis's steps are ~2 cm).
FLAT_PATCH_RANGE_M = 0.01


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI)
    return path


def slip_histogram(
    slip_m: np.ndarray, flags: np.ndarray, threshold_m: float, path: Path, label: str = 'slip'
) -> Path:
    """Histogram of slip with a log count axis, all vs unfiltered footholds (thesis Fig 4.1)."""
    fig = Figure(figsize=(6.4, 4.0))
    ax = fig.add_subplot()
    finite = np.isfinite(slip_m)
    top = max(float(np.max(slip_m[finite])) if finite.any() else 0.0, threshold_m * 2)
    bins = np.linspace(0.0, top, HISTOGRAM_BINS + 1)
    ax.hist(slip_m[finite], bins=bins, color='0.7', label=f'all ({finite.sum()})')
    kept = finite & (flags == 0)
    ax.hist(
        slip_m[kept],
        bins=bins,
        color='tab:red',
        alpha=0.7,
        label=f'no filter fired ({kept.sum()})',
    )
    ax.axvline(
        threshold_m,
        color='k',
        linestyle='--',
        linewidth=1,
        label=f'slip threshold {threshold_m * 100:.0f} cm',
    )
    ax.set_yscale('log')
    ax.set_xlabel('slip: touchdown to lift-off distance [m]')
    ax.set_ylabel('footholds (log scale)')
    ax.set_title(f'Slip distribution, {label}')
    ax.legend()
    fig.tight_layout()
    return _save(fig, path)


def footholds_on_terrain(
    terrain: object | None,
    terrain_id: str,
    xy_m: np.ndarray,
    slip_m: np.ndarray,
    path: Path,
    rng: np.random.Generator,
    label: str = 'slip',
) -> Path:
    """Touchdown points over the terrain, coloured by slip, with a colour bar (thesis Fig 4.2)."""
    fig = Figure(figsize=(7.0, 6.0))
    ax = fig.add_subplot()
    if terrain is not None:
        x_min, x_max, y_min, y_max = terrain.extent_m
        image = ax.imshow(
            terrain.heights_m,
            origin='lower',
            cmap='gray_r',
            extent=(x_min, x_max, y_min, y_max),
            interpolation='nearest',
        )
        fig.colorbar(
            image,
            ax=ax,
            label='terrain height [m] (dark = high)',
            shrink=0.6,
            location='bottom',
            pad=0.08,
        )
    if xy_m.shape[0] > MAX_POINTS_PER_TERRAIN:
        pick = np.sort(rng.choice(xy_m.shape[0], MAX_POINTS_PER_TERRAIN, replace=False))
        xy_m, slip_m = xy_m[pick], slip_m[pick]
    order = np.argsort(slip_m)  # heavy slips drawn on top
    finite = slip_m[np.isfinite(slip_m)]
    vmax = float(np.percentile(finite, SLIP_COLOUR_PERCENTILE)) if finite.size else 1.0
    points = ax.scatter(
        xy_m[order, 0],
        xy_m[order, 1],
        c=slip_m[order],
        s=4,
        cmap='plasma',
        vmin=0.0,
        vmax=max(vmax, 1e-6),
    )
    fig.colorbar(points, ax=ax, label=f'{label} [m]', shrink=0.8)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_aspect('equal')
    if terrain is None:
        where = ' (terrain file not found)'
    else:  # the family and level of a family terrain, the slope and steps of a thesis one
        level = getattr(terrain, 'difficulty_label', None)
        where = f' ({level})' if level else ''
    ax.set_title(f'Footholds on {terrain_id}{where}')
    fig.tight_layout()
    return _save(fig, path)


def fired_filters(flags: int) -> list[str]:
    """Names of the filters whose bit is set."""
    return [name for i, name in enumerate(FILTER_NAMES) if flags & (1 << i)]


def patch_gallery(
    rows: np.ndarray, h5: h5py.File, config: DatasetConfig, title: str, path: Path
) -> Path:
    """Normalised patches with the stance contact path in red (thesis Figs 4.3 and 4.4)."""
    group, paths = h5[FOOTHOLDS], h5[PATHS]
    fig = Figure(figsize=(2.6 * GALLERY_COLUMNS, 2.9 * GALLERY_ROWS + 0.4))
    fig.suptitle(
        title + '\n+col forward, +row left; red: contact path, blue: ball centre, o patch centre',
        fontsize=10,
    )
    for k in range(GALLERY_COLUMNS * GALLERY_ROWS):
        ax = fig.add_subplot(GALLERY_ROWS, GALLERY_COLUMNS, k + 1)
        ax.set_xticks([])
        ax.set_yticks([])
        if k >= len(rows):
            ax.axis('off')
            continue
        i = int(rows[k])
        image = ax.imshow(
            group['heightmap'][i],
            origin='lower',
            cmap='gray',
            vmin=PATCH_GREY_RANGE[0],
            vmax=PATCH_GREY_RANGE[1],
        )
        start, length = int(group['path_start'][i]), int(group['path_length'][i])
        centre, heading = patch_centre_and_heading(group, i)
        for name, colour in (('position_m', 'red'), ('foot_centre_m', 'tab:blue')):
            if name in paths:
                xy = paths[name][start : start + length, :2]
                prow, pcol = path_in_patch_px(xy, centre, heading, config)
                ax.plot(pcol, prow, color=colour, linewidth=1.2)
        ax.plot([config.centre_px], [config.centre_px], 'o', color='red', markersize=3)
        ax.set_xlim(-0.5, config.patch_size_px - 0.5)
        ax.set_ylim(-0.5, config.patch_size_px - 0.5)
        fired = fired_filters(int(group['filter_flags'][i])) or ['kept']
        ax.set_title(
            f'{FOOT_NAMES[group["foot_id"][i]]} {label_text(group, i)}\n{", ".join(fired)}',
            fontsize=8,
        )
    fig.tight_layout(rect=(0.0, 0.0, 0.92, 1.0))
    if rows.size:
        bar_axes = fig.add_axes((0.93, 0.15, 0.015, 0.7))
        fig.colorbar(image, cax=bar_axes, label='X (0.5 = touchdown height, 0.25 = 3 cm)')
    return _save(fig, path)


def patch_centre_and_heading(group: h5py.Group, i: int) -> tuple[np.ndarray, float]:
    """World xy and heading the patch of row i is centred on (older files: the touchdown)."""
    if 'patch_centre_m' in group:
        return group['patch_centre_m'][i, :2], float(group['patch_heading_rad'][i])
    return group['touchdown_position_m'][i, :2], float(group['body_yaw_rad'][i])


def label_text(group: h5py.Group, i: int) -> str:
    """Both labels of row i in cm (ball centre first, where the file has it)."""
    contact = f'contact {group["slip_m"][i] * 100:.1f} cm'
    if 'foot_slip_m' in group and group['has_foot_centre'][i]:
        return f'ball {group["foot_slip_m"][i] * 100:.1f} / {contact}'
    return contact


def plotted_label(group: h5py.Group, target: str | None) -> tuple[np.ndarray, str]:
    """The label the figures show (default: the ball centre, else the contact point) and its name.

    Rows without a ball centre (format-1 recordings) get NaN under the ball-centre label.
    """
    if target is not None and target not in TARGETS:
        raise DatasetError(f'unknown target {target!r}; choose one of {TARGETS}')
    has_foot = 'foot_slip_m' in group
    if target == TARGET_FOOT and not has_foot:
        raise DatasetError(
            'the dataset has no ball-centre label foot_slip_m (built from format-1 '
            'recordings); plot it with --target contact'
        )
    if target == TARGET_CONTACT or not has_foot:
        return group['slip_m'][()], 'contact-point label slip_m'
    label = group['foot_slip_m'][()].astype(np.float64)
    label[~group['has_foot_centre'][()].astype(bool)] = np.nan
    return label, 'ball-centre label foot_slip_m'


def _kept_labels(group: h5py.Group) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{label name: (slip per row, rows kept by every filter that have the label)}."""
    kept = group['filter_flags'][()] == 0
    labels = {'contact (slip_m)': (group['slip_m'][()], kept)}
    if 'foot_slip_m' in group:
        has = group['has_foot_centre'][()].astype(bool)
        labels['ball centre (foot_slip_m)'] = (group['foot_slip_m'][()], kept & has)
    return labels


def heavy_slip_rates(h5: h5py.File) -> dict[str, dict[str, float]]:
    """Heavy-slip rate (> contract boundary) of the unfiltered footholds under each label."""
    out = {}
    for name, (slip, rows) in _kept_labels(h5[FOOTHOLDS]).items():
        heavy = int(np.count_nonzero(contract.is_heavy_slip(slip[rows])))
        n = int(np.count_nonzero(rows))
        out[name] = {'footholds': n, 'heavy': heavy, 'rate': heavy / n if n else float('nan')}
    return out


def heavy_slips_on_flat(
    h5: h5py.File, range_m: float = FLAT_PATCH_RANGE_M
) -> dict[str, dict[str, float]]:
    """Per label: kept heavy slips whose stored patch spans less than range_m in height.

    Such a patch has no step edge, so these are slips on flat (rough) ground; 'largest_m' is
    the largest of them (NaN if none).
    """
    group = h5[FOOTHOLDS]
    out = {}
    for name, (slip, rows) in _kept_labels(group).items():
        heavy = np.flatnonzero(rows & contract.is_heavy_slip(np.nan_to_num(slip)))
        patches = group['heightmap_raw_m'][heavy] if heavy.size else np.zeros((0, 1, 1))
        flat = np.ptp(patches.reshape(heavy.size, -1), axis=1) < range_m
        largest = float(slip[heavy][flat].max()) if flat.any() else float('nan')
        out[name] = {'heavy': int(heavy.size), 'on_flat': int(flat.sum()), 'largest_m': largest}
    return out


def rates_text(h5: h5py.File) -> str:
    """The text of heavy_slip_rates.txt: rates per label, and how many lie on flat patches."""
    boundary = contract.HEAVY_SLIP_BOUNDARY_M
    lines = [f'heavy slip (> {boundary} m) of unfiltered footholds, per label:'] + [
        f'  {name}: {r["heavy"]} of {r["footholds"]} ({100 * r["rate"]:.1f} %)'
        for name, r in heavy_slip_rates(h5).items()
    ]
    lines.append(
        f'of them on flat patches (height range of the stored patch < {FLAT_PATCH_RANGE_M} m: '
        'no step edge), per label:'
    )
    lines += [
        f'  {name}: {r["on_flat"]} of {r["heavy"]}'
        + (f', largest {r["largest_m"]:.4f} m' if r['on_flat'] else '')
        for name, r in heavy_slips_on_flat(h5).items()
    ]
    return '\n'.join(lines) + '\n'


def _gallery_rows(
    slip: np.ndarray, flags: np.ndarray, threshold_m: float, rng: np.random.Generator
) -> dict[str, np.ndarray]:
    """Row choices: random kept with little slip, kept with the most slip, filtered examples."""
    n = GALLERY_COLUMNS * GALLERY_ROWS
    kept = np.flatnonzero((flags == 0) & np.isfinite(slip))
    little = kept[slip[kept] <= threshold_m]
    little = np.sort(rng.choice(little, min(n, little.size), replace=False))
    heavy = kept[np.argsort(slip[kept])[::-1][:n]]
    filtered = []
    for bit in range(len(FILTER_NAMES)):  # one example of each filter first, then any
        candidates = np.flatnonzero(flags & (1 << bit))
        if candidates.size:
            filtered.append(int(rng.choice(candidates)))
    others = np.setdiff1d(np.flatnonzero(flags), filtered)
    extra = rng.choice(others, min(n - len(filtered), others.size), replace=False)
    return {
        'little_slip': little,
        'heavy_slip': heavy,
        'filtered': np.array(filtered + sorted(int(e) for e in extra), dtype=np.int64),
    }


def plot_dataset(
    dataset_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    terrains_dir: str | os.PathLike[str] | None = None,
    seed: int = 0,
    terrain_loader: TerrainLoader | None = None,
    target: str | None = None,
) -> list[Path]:
    """Write the dataset figures as PNG files into out_dir and return their paths.

    `target` picks the label the figures show (reader.TARGETS; default: the training default,
    the ball centre, where the file has it).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    try:
        h5 = h5py.File(dataset_path, 'r')
    except OSError as err:
        raise DatasetError(f'{dataset_path} is not a readable HDF5 file: {err}') from err
    with h5:
        config = DatasetConfig.from_json(h5.attrs['config_json'])
        columns = read_columns(h5, ['filter_flags', 'terrain_id', 'touchdown_position_m'])
        slip, label = plotted_label(h5[FOOTHOLDS], target)
        flags = columns['filter_flags']
        threshold_m = config.slip_threshold_m
        written = [slip_histogram(slip, flags, threshold_m, out / 'slip_histogram.png', label)]
        terrains = Path(terrains_dir or h5.attrs.get('terrains_dir', '.'))
        cache = TerrainCache(terrains, terrain_loader or default_terrain_loader(), 1)
        for terrain_id in sorted(set(columns['terrain_id'])):
            mask = columns['terrain_id'] == terrain_id
            try:
                terrain = cache.get(terrain_id)
            except DatasetError:
                terrain = None
            written.append(
                footholds_on_terrain(
                    terrain,
                    terrain_id,
                    columns['touchdown_position_m'][mask, :2],
                    slip[mask],
                    out / f'footholds_on_{terrain_id}.png',
                    rng,
                    label,
                )
            )
        titles = {
            'little_slip': f'Kept footholds with little slip ({label})',
            'heavy_slip': f'Kept footholds with the most slip ({label})',
            'filtered': 'Filtered footholds (titles: filters that fired)',
        }
        for name, rows in _gallery_rows(slip, flags, threshold_m, rng).items():
            written.append(
                patch_gallery(rows, h5, config, titles[name], out / f'patches_{name}.png')
            )
        rates_path = out / 'heavy_slip_rates.txt'
        rates_path.write_text(rates_text(h5))
        written.append(rates_path)
        (out / 'last_build_report.json').write_text(
            json.dumps(json.loads(h5.attrs.get('last_report_json', '{}')), indent=2) + '\n'
        )
    return written
