"""The configs of `foothold scoremap`, without torch or matplotlib: the one home of their
defaults (the CLI reads them for its help; scoremap_command.py and zoom_window.py use them)."""

from __future__ import annotations

from dataclasses import dataclass

from foothold_learning.errors import TerrainInputError

SLOW_REGION_PX = 24  # side of the square of grid cells scored patch by patch (reference)
ZOOM_HALF_M = 1.5  # a 3 m window: a few body lengths, 300 px at 1 cm
MIN_ZOOM_PX = 2  # a window narrower than this cannot be drawn with isolines


@dataclass(frozen=True)
class ZoomWindow:
    """Where the zoomed window is: centre (x, y) in the terrain frame, square side."""

    centre_xy_m: tuple[float, float] = (0.0, 0.0)  # (0, 0): the terrain centre
    size_m: float = 2.0 * ZOOM_HALF_M

    def check(self, shape: tuple[int, int], resolution_m: float) -> None:
        """Raise TerrainInputError if the window is too small or its centre off the terrain."""
        if not self.size_m >= MIN_ZOOM_PX * resolution_m:
            raise TerrainInputError(
                f'--zoom-size-m {self.size_m:g} is smaller than {MIN_ZOOM_PX} pixels '
                f'({MIN_ZOOM_PX * resolution_m:g} m); give a few metres, e.g. 3'
            )
        half_x = (shape[1] - 1) / 2 * resolution_m
        half_y = (shape[0] - 1) / 2 * resolution_m
        x, y = self.centre_xy_m
        if not (abs(x) <= half_x and abs(y) <= half_y):
            raise TerrainInputError(
                f'--zoom-centre {x:g} {y:g} m is off the terrain (x and y within '
                f'+-{half_x:g} m, +-{half_y:g} m of its centre)'
            )
