"""Where a ball foot is supported, from the height map alone (plain numpy, any terrain).

A ball foot of radius r standing at (x, y) can touch the terrain inside its support disc: the
disc of radius r around (x, y). The foot is **supported** there when that disc lies on one
surface (its heights span at most `SUPPORT_TOLERANCE_M`) and that surface is not the floor of
a gap. A disc that spans more straddles a step, a stone edge or a gap's rim, where the ball
rests on an edge and can roll off.

A point lies in a **gap** when, along some horizontal axis, the terrain on both sides within
`GAP_REACH_M` rises more than `GAP_DEPTH_M` above it: a trench, the space between stones, a
pit. A lower stair next to its riser rises on one side only and is no gap; a trench wider
than twice `GAP_REACH_M` is lower ground. A ball is in a gap when its bottom is.

These definitions are geometric and do not know which generator made the terrain: the start
placement, the swing clearance, the oracle foothold arm and the failure causes all use them.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from foothold_sim.terrain import Terrain

SUPPORT_TOLERANCE_M = 0.03  # a support disc spanning more than this is not one surface
GAP_REACH_M = 0.10  # a gap's sides are looked for this far on each side (a leg's footprint)
GAP_DEPTH_M = 0.05  # two ball radii: a hole this deep holds the ball below both rims
GAP_AXES = 4  # horizontal axes (0, 45, 90, 135 deg) along which both sides are compared
START_SEARCH_M = 0.6  # a start moves at most this far to put its four feet on support
START_EDGE_MARGIN_M = 0.5  # as foothold_sim.world.PLACEMENT_EDGE_MARGIN_M


def disc_offsets(radius_m: float, spacing_m: float) -> np.ndarray:
    """(K, 2) offsets of a square grid at `spacing_m` inside the disc of `radius_m` (centre
    first), plus 8 points on its rim so that a thin edge inside the disc is never missed."""
    n = int(math.floor(radius_m / spacing_m + 1e-9))
    steps = np.arange(-n, n + 1) * spacing_m
    dx, dy = np.meshgrid(steps, steps)
    grid = np.column_stack((dx.ravel(), dy.ravel()))
    grid = grid[np.hypot(grid[:, 0], grid[:, 1]) <= radius_m + 1e-9]
    grid = grid[np.argsort(np.hypot(grid[:, 0], grid[:, 1]), kind='stable')]
    angles = np.arange(8) * (math.pi / 4.0)
    rim = radius_m * np.column_stack((np.cos(angles), np.sin(angles)))
    return np.vstack((grid, rim))


def disc_heights(terrain: Terrain, xy: npt.ArrayLike, radius_m: float) -> np.ndarray:
    """(N, K) terrain heights (bilinear) sampled over the disc of `radius_m` around each of
    the (N, 2) points `xy`, at the terrain's resolution."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    offsets = disc_offsets(radius_m, float(terrain.resolution_m))
    x = xy[:, None, 0] + offsets[None, :, 0]
    y = xy[:, None, 1] + offsets[None, :, 1]
    return np.asarray(terrain.height_at(x, y), dtype=np.float64).reshape(x.shape)


def height_span(terrain: Terrain, xy: npt.ArrayLike, radius_m: float) -> np.ndarray:
    """(N,) max - min of the terrain within `radius_m` of each point."""
    heights = disc_heights(terrain, xy, radius_m)
    return heights.max(axis=1) - heights.min(axis=1)


def gap_depth(terrain: Terrain, xy: npt.ArrayLike, bottom_m: npt.ArrayLike) -> np.ndarray:
    """(N,) how far the lower of the two sides rises above `bottom_m` (N,), on the axis where
    that is largest: for each axis the highest terrain along each half-ray up to GAP_REACH_M,
    the lower of the two, minus the bottom."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    bottom = np.broadcast_to(np.asarray(bottom_m, dtype=np.float64), (len(xy),))
    step = float(terrain.resolution_m)
    dist = np.arange(1, int(round(GAP_REACH_M / step)) + 1) * step
    angles = np.arange(2 * GAP_AXES) * (math.pi / GAP_AXES)  # axis k: angles k and k + pi
    dx = np.cos(angles)[:, None] * dist[None, :]
    dy = np.sin(angles)[:, None] * dist[None, :]
    x = xy[:, 0, None, None] + dx[None]
    y = xy[:, 1, None, None] + dy[None]
    tops = np.asarray(terrain.height_at(x, y), dtype=np.float64).reshape(x.shape).max(axis=2)
    sides = np.minimum(tops[:, :GAP_AXES], tops[:, GAP_AXES:])
    return sides.max(axis=1) - bottom


def supported(
    terrain: Terrain,
    xy: npt.ArrayLike,
    radius_m: float,
    tolerance_m: float = SUPPORT_TOLERANCE_M,
) -> np.ndarray:
    """(N,) bool: the disc of `radius_m` around each point lies on one surface (its heights
    span at most `tolerance_m`) that is not the floor of a gap. Pass the ball radius plus an
    edge margin to ask for a foothold that keeps that margin to every edge."""
    heights = disc_heights(terrain, xy, radius_m)
    top = heights.max(axis=1)
    flat = top - heights.min(axis=1) <= tolerance_m
    return flat & (gap_depth(terrain, xy, top) <= GAP_DEPTH_M)


def in_gap(terrain: Terrain, ball_centres_m: npt.ArrayLike, radius_m: float) -> np.ndarray:
    """(N,) bool: the bottom of each ball (centre (x, y, z) minus `radius_m`) lies in a gap."""
    centres = np.asarray(ball_centres_m, dtype=np.float64).reshape(-1, 3)
    return gap_depth(terrain, centres[:, :2], centres[:, 2] - radius_m) > GAP_DEPTH_M


def path_top(terrain: Terrain, xy: npt.ArrayLike, radius_m: float) -> np.ndarray:
    """(N,) highest terrain within `radius_m` of each point (the top a foot there must clear)."""
    return disc_heights(terrain, xy, radius_m).max(axis=1)


def stance_feet_xy(nominal_feet_m: npt.ArrayLike, x_m: float, y_m: float, yaw_rad: float):
    """(4, 2) world xy of the nominal stance feet (trunk-frame (4, 3)) of a robot at (x, y)
    heading `yaw_rad`."""
    feet = np.asarray(nominal_feet_m, dtype=np.float64)[:, :2]
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.column_stack(
        (x_m + c * feet[:, 0] - s * feet[:, 1], y_m + s * feet[:, 0] + c * feet[:, 1])
    )


def start_supported(
    terrain: Terrain,
    nominal_feet_m: npt.ArrayLike,
    x_m: float,
    y_m: float,
    yaw_rad: float,
    radius_m: float,
) -> np.ndarray:
    """(4,) bool: each nominal foothold of a start at (x, y, yaw) is supported."""
    return supported(terrain, stance_feet_xy(nominal_feet_m, x_m, y_m, yaw_rad), radius_m)


def nearest_supported_start(
    terrain: Terrain,
    nominal_feet_m: npt.ArrayLike,
    x_m: float,
    y_m: float,
    yaw_rad: float,
    radius_m: float,
    search_m: float = START_SEARCH_M,
) -> tuple[float, float] | None:
    """The start (x, y) nearest to the given one, on a 1 cm grid within `search_m`, whose
    four nominal footholds are all supported (the heading is kept); None when there is none."""
    step = float(terrain.resolution_m)
    offsets = disc_offsets(search_m, step)[:-8]  # the grid, nearest first (no rim points)
    feet = np.asarray(nominal_feet_m, dtype=np.float64)
    foot_xy = stance_feet_xy(feet, 0.0, 0.0, yaw_rad)
    for chunk in np.array_split(offsets, max(1, len(offsets) // 256)):
        centres = np.array([x_m, y_m]) + chunk
        points = (centres[:, None, :] + foot_xy[None, :, :]).reshape(-1, 2)
        ok = supported(terrain, points, radius_m).reshape(len(chunk), 4).all(axis=1)
        inside = [terrain.contains(*p, START_EDGE_MARGIN_M) for p in centres]
        ok &= np.array(inside, dtype=bool)
        if ok.any():
            best = centres[int(np.argmax(ok))]
            return float(best[0]), float(best[1])
    return None
