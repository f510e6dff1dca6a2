"""The zoomed score-map window: a few metres at full resolution, with isolines.

The overview of a 20 m terrain shows 1 cm step edges thinner than a figure pixel (a wall of
blue); this window shows the same scores unstrided around a centre (default the terrain
centre), so the edges and their predicted slip are visible.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import TwoSlopeNorm

from foothold_learning import contract
from foothold_learning.maps.map_configs import ZOOM_HALF_M
from foothold_learning.reporting.figures import N_ISOLINES, SCORE_CMAP, save_figure


def window_slices(
    shape: tuple[int, int], resolution_m: float, centre_xy_m: tuple[float, float], half_m: float
) -> tuple[slice, slice]:
    """Row and column slices of the square window around a world point (clipped to the map)."""
    rows, cols = shape
    half_px = int(round(half_m / resolution_m))
    row, col = contract.world_to_pixel(shape, resolution_m, centre_xy_m[0], centre_xy_m[1])
    c_row, c_col = int(round(float(row))), int(round(float(col)))
    r0, c0 = max(c_row - half_px, 0), max(c_col - half_px, 0)
    return slice(r0, min(c_row + half_px + 1, rows)), slice(c0, min(c_col + half_px + 1, cols))


def plot_scoremap_zoom(
    heights_m: np.ndarray,
    scores: dict[str, np.ndarray],
    path: str | Path,
    title: str,
    resolution_m: float = 0.01,
    centre_xy_m: tuple[float, float] = (0.0, 0.0),
    half_m: float = ZOOM_HALF_M,
    centre_m: float | None = None,
) -> Path:
    """Heights and each model's scores in the window, every panel with the height isolines."""
    rs, cs = window_slices(heights_m.shape, resolution_m, centre_xy_m, half_m)
    heights = heights_m[rs, cs]
    rows, cols = heights_m.shape
    x = (np.arange(cs.start, cs.stop) - (cols - 1) / 2) * resolution_m
    y = (np.arange(rs.start, rs.stop) - (rows - 1) / 2) * resolution_m
    extent = (x[0], x[-1], y[0], y[-1])
    levels = np.linspace(np.nanmin(heights), np.nanmax(heights), N_ISOLINES + 2)[1:-1]
    windows = {name: score[rs, cs] for name, score in scores.items()}
    finite = np.concatenate([w[np.isfinite(w)] for w in windows.values()] or [np.zeros(1)])
    lo, hi = np.percentile(finite, (1, 99)) if finite.size else (0.0, 1.0)
    centre = centre_m if centre_m is not None and lo < centre_m < hi else (lo + hi) / 2
    norm = TwoSlopeNorm(vcenter=centre, vmin=min(lo, centre - 1e-6), vmax=max(hi, centre + 1e-6))
    fig, axes = plt.subplots(1, 1 + len(windows), figsize=(5.5 * (1 + len(windows)), 5.0))
    axes = np.atleast_1d(axes)
    shown = axes[0].imshow(
        heights * 100.0, origin='lower', extent=extent, cmap='gist_earth', interpolation='nearest'
    )
    fig.colorbar(shown, ax=axes[0], label='height [cm]', fraction=0.046)
    axes[0].set(title='heights', xlabel='x [m]', ylabel='y [m]')
    for ax, (name, window) in zip(axes[1:], windows.items()):
        image = ax.imshow(
            window,
            origin='lower',
            extent=extent,
            cmap=SCORE_CMAP,
            norm=norm,
            interpolation='nearest',
        )
        fig.colorbar(image, ax=ax, label='predicted slip [m]', fraction=0.046)
        ax.set(title=f'{name.upper()} predicted slip', xlabel='x [m]')
    for ax in axes:
        ax.contour(x, y, heights, levels=levels, colors='k', linewidths=0.5, alpha=0.7)
    fig.suptitle(
        f'{title} (window {2 * half_m:g} m around ({centre_xy_m[0]:g}, {centre_xy_m[1]:g}) m)'
    )
    return save_figure(fig, path)
