"""The zoomed score-map window: the right pixels, at full resolution, in a figure."""

from __future__ import annotations

import numpy as np

from foothold_learning.maps.zoom_window import plot_scoremap_zoom, window_slices


def test_window_is_centred_on_the_world_point_and_clipped_to_the_map():
    rows, cols = window_slices((2049, 2049), 0.01, (0.0, 0.0), 1.5)
    assert (rows.start, rows.stop, cols.start, cols.stop) == (874, 1175, 874, 1175)
    rows, cols = window_slices((2049, 2049), 0.01, (9.5, -2.0), 1.5)
    assert cols.stop == 2049 and cols.start == 1024 + 950 - 150
    assert rows.start == 1024 - 200 - 150


def test_zoom_figure_is_written(tmp_path):
    heights = np.zeros((401, 401))
    heights[:, 200:] = 0.06  # a step edge through the centre
    scores = {
        'cnn': np.where(np.abs(np.arange(401) - 200) < 3, 0.03, 0.005)[None, :].repeat(401, axis=0)
    }
    path = plot_scoremap_zoom(
        heights, scores, tmp_path / 'zoom.png', 'edge', 0.01, half_m=0.5, centre_m=0.02
    )
    assert path.stat().st_size > 10_000
