"""Figures of the thesis (4.1, 4.5, 4.7, 4.8) and the reviewer's 4-panel score-map figure."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LightSource, TwoSlopeNorm

from foothold_learning.artifacts import atomic_path

COLOUR_BAR_TICKS = 7
SCORE_CMAP = 'RdBu_r'  # diverging: blue little slip, red heavy slip (thesis 4.2: red = bad)
DPI = 110
MAX_DISPLAY_PX = 600  # larger maps are shown strided (figures only, never the data)
MAX_SURFACE_PX = 150  # the 3D surface mesh is coarser still
N_ISOLINES = 8
COLOURS = {
    'mean': '0.5',
    'median': '0.7',
    'svr': 'tab:orange',
    'cnn': 'tab:blue',
    'cnn_thesis': 'tab:blue',
    'cnn_modern': 'tab:green',
}


def save_figure(fig: plt.Figure, path: str | Path | None, overwrite: bool = True) -> Path | bytes:
    """Save a PNG atomically and close the figure; without a path return the PNG bytes."""
    if path is None:
        buffer = io.BytesIO()
        fig.savefig(buffer, format='png', dpi=DPI, bbox_inches='tight')
        plt.close(fig)
        return buffer.getvalue()
    with atomic_path(path, overwrite) as tmp:
        fig.savefig(tmp, format='png', dpi=DPI, bbox_inches='tight')
    plt.close(fig)
    return Path(path)


def plot_training_curve(history: list[dict], best_epoch: int, path: str | Path) -> Path:
    """Training and validation RMSE per epoch, best epoch marked (thesis Fig 4.8)."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    epochs = [h['epoch'] for h in history]
    ax.plot(epochs, [h['train_rmse_m'] for h in history], label='training')
    if history and 'val_rmse_m' in history[0]:
        ax.plot(epochs, [h['val_rmse_m'] for h in history], label='validation')
    ax.axvline(best_epoch, color='0.5', linestyle=':', label=f'kept: epoch {best_epoch}')
    ax.set(xlabel='epoch', ylabel='RMSE [m]', title='CNN training (thesis Fig. 4.8)')
    ax.legend()
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


def plot_scatter(
    panels: dict[str, tuple[np.ndarray, np.ndarray]],
    path: str | Path,
    title: str,
    boundary_m: float | None = None,
) -> Path:
    """Prediction vs label, one panel per model (thesis Figs 4.5 and 4.7)."""
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 4), squeeze=False)
    everything = np.concatenate([np.concatenate(p) for p in panels.values()])
    lo, hi = float(np.min(everything)), float(np.max(everything))
    for ax, (name, (prediction, target)) in zip(axes[0], panels.items()):
        error = np.sqrt(np.mean((np.asarray(prediction) - target) ** 2))
        ax.scatter(target, prediction, s=4, alpha=0.4, color=COLOURS.get(name, 'k'))
        ax.plot([lo, hi], [lo, hi], 'k--', linewidth=0.8, label='prediction = label')
        if boundary_m is not None:
            ax.axvline(boundary_m, color='0.6', linewidth=0.8, linestyle=':')
        ax.set(
            xlabel='label: slip [m]',
            ylabel='prediction [m]',
            title=f'{name.upper()}  RMSE {error:.4f} m  (n={len(target)})',
        )
        ax.set_aspect('equal', adjustable='box')
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return save_figure(fig, path)


def plot_learning_curve(curve: dict, path: str | Path) -> Path:
    """Validation RMSE against training footholds per model: mean +- std over seeds."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for name, values in curve['rmse_m'].items():
        ax.errorbar(
            curve['n_train'],
            values['mean'],
            yerr=values['std'],
            fmt='o-',
            capsize=3,
            label=name,
            color=COLOURS.get(name, 'k'),
        )
    budget = curve.get('cnn_budget')
    note = (
        f', CNN up to {budget["epochs"]} epochs, patience {budget["patience_epochs"]}'
        if budget
        else ''
    )
    ax.set(
        xlabel='training footholds',
        ylabel='validation RMSE [m]',
        xscale='log',
        title=f'Learning curve (mean +- std over {len(curve["seeds"])} seeds{note})',
    )
    ax.title.set_fontsize(9)
    ax.legend()
    ax.grid(alpha=0.3, which='both')
    return save_figure(fig, path)


def plot_slip_histogram(
    slip_m: np.ndarray, boundary_m: float, path: str | Path | None = None
) -> Path | bytes:
    """Distribution of slip labels on a log count axis (thesis Fig 4.1)."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.hist(slip_m, bins=60, color='tab:blue')
    ax.axvline(
        boundary_m,
        color='tab:red',
        linestyle='--',
        label=f'little / heavy slip boundary {boundary_m} m',
    )
    ax.set(yscale='log', xlabel='slip [m]', ylabel='footholds', title='Slip labels')
    ax.legend()
    return save_figure(fig, path)


def _stride(shape: tuple[int, int], limit: int) -> int:
    """Step that brings the longer side to at most `limit` pixels."""
    return max(1, int(np.ceil(max(shape) / limit)))


def _heading_arrow(ax: plt.Axes, heading_rad: float | None, extent: tuple) -> None:
    """Draw the walking direction as an arrow in the lower left corner."""
    if heading_rad is None:
        return
    span = min(extent[1] - extent[0], extent[3] - extent[2])
    x0, y0, length = extent[0] + 0.12 * span, extent[2] + 0.12 * span, 0.08 * span
    ax.annotate(
        '',
        xy=(x0 + length * np.cos(heading_rad), y0 + length * np.sin(heading_rad)),
        xytext=(x0, y0),
        arrowprops={'arrowstyle': '->', 'color': 'k', 'lw': 2},
    )


def plot_scoremap(
    heights_m: np.ndarray,
    scores: dict[str, np.ndarray],
    path: str | Path,
    title: str,
    resolution_m: float = 0.01,
    centre_m: float | None = None,
    heading_rad: float | None = None,
) -> Path:
    """The reviewer's figure (thesis 4.3): 3D shaded heights, isolines, score maps + isolines.

    Score maps share one diverging colour map and one colour bar, centred at centre_m (the
    little/heavy slip boundary); every panel carries the same height isolines.
    """
    step = _stride(heights_m.shape, MAX_DISPLAY_PX)
    heights = heights_m[::step, ::step]
    rows, cols = heights.shape
    half_x = (heights_m.shape[1] - 1) / 2 * resolution_m
    half_y = (heights_m.shape[0] - 1) / 2 * resolution_m
    extent = (-half_x, half_x, -half_y, half_y)
    x = np.linspace(-half_x, half_x, cols)
    y = np.linspace(-half_y, half_y, rows)
    levels = np.linspace(np.nanmin(heights), np.nanmax(heights), N_ISOLINES + 2)[1:-1]
    fig = plt.figure(figsize=(13, 11))
    ax3d = fig.add_subplot(2, 2, 1, projection='3d')
    surf = _stride(heights.shape, MAX_SURFACE_PX)
    grid_x, grid_y = np.meshgrid(x[::surf], y[::surf])
    z = heights[::surf, ::surf]
    shade = LightSource(azdeg=315, altdeg=45).shade(
        z, cmap=plt.get_cmap('gist_earth'), vert_exag=20, blend_mode='soft'
    )
    ax3d.plot_surface(
        grid_x,
        grid_y,
        z,
        facecolors=shade,
        rstride=1,
        cstride=1,
        linewidth=0,
        antialiased=False,
        shade=False,
    )
    ax3d.set(title='terrain (3D, shaded)', xlabel='x [m]', ylabel='y [m]', zlabel='h [m]')
    ax3d.set_box_aspect((cols, rows, 0.25 * max(rows, cols)))
    ax_iso = fig.add_subplot(2, 2, 2)
    lines = ax_iso.contour(x, y, heights, levels=levels, colors='k', linewidths=0.6)
    ax_iso.clabel(lines, fmt=lambda v: f'{v * 100:.1f} cm', fontsize=6)
    ax_iso.set(title='height isolines', xlabel='x [m]', ylabel='y [m]', aspect='equal')
    _heading_arrow(ax_iso, heading_rad, extent)
    finite = np.concatenate([s[np.isfinite(s)] for s in scores.values()] or [np.zeros(1)])
    lo, hi = np.percentile(finite, (1, 99)) if finite.size else (0.0, 1.0)
    centre = centre_m if centre_m is not None and lo < centre_m < hi else (lo + hi) / 2
    norm = TwoSlopeNorm(vcenter=centre, vmin=min(lo, centre - 1e-6), vmax=max(hi, centre + 1e-6))
    image = None
    for k, (name, score) in enumerate(scores.items()):
        ax = fig.add_subplot(2, 2, 3 + k)
        image = ax.imshow(
            score[::step, ::step],
            origin='lower',
            extent=extent,
            cmap=SCORE_CMAP,
            norm=norm,
            interpolation='nearest',
        )
        ax.contour(x, y, heights, levels=levels, colors='k', linewidths=0.5, alpha=0.7)
        ax.set(title=f'{name.upper()} predicted slip', xlabel='x [m]', ylabel='y [m]')
        _heading_arrow(ax, heading_rad, extent)
    if image is not None:
        bar = fig.colorbar(
            image, ax=fig.axes[2:], orientation='horizontal', fraction=0.05, pad=0.08
        )
        # A two-slope norm crowds linear ticks on its longer side: place them evenly in colour.
        bar.set_ticks([norm.inverse(v) for v in np.linspace(0.0, 1.0, COLOUR_BAR_TICKS)])
        bar.ax.xaxis.set_major_formatter(lambda v, _: f'{v * 100:.1f} cm')
        bar.set_label('predicted slip (blue: good foothold, red: bad)')
    fig.suptitle(title)
    return save_figure(fig, path)


def plot_crossval(result: dict, path: str | Path) -> Path:
    """Per held-out terrain: natural RMSE and ROC-AUC of every model (paired across folds)."""
    from foothold_learning.evaluation.crossval import fold_value  # the one rule for usable folds

    terrains = [f['terrain'] for f in result['folds']]
    panels = (
        ('rmse_m', 'RMSE [m]', ['mean', *result['models']]),
        ('roc_auc', 'ROC-AUC', result['models']),
    )
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for ax, (metric, label, names) in zip(axes, panels):
        for name in names:
            values = [fold_value(f, 'test_natural', metric, name) for f in result['folds']]
            ax.plot(
                terrains,
                [np.nan if v is None else v for v in values],
                'o-',
                label=name,
                color=COLOURS.get(name),
            )
        ax.set(xlabel='held-out terrain', ylabel=label, title=f'natural held-out {label}')
        ax.tick_params(axis='x', labelrotation=45)
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.suptitle('Leave-one-terrain-out (folds too small to say anything are gaps)')
    return save_figure(fig, path)
