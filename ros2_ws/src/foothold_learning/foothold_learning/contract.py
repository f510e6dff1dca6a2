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

Normaliser: X = 0.5 * (h - h[c, c]) / HEIGHTMAP_SCALE_M + 0.5 (docs/architecture.md). It is
linear and never clips: relief beyond +-6 cm of the centre (the gaps and stairs of the terrain
families) lies outside [0, 1] in proportion, e.g. -0.5 over a 12 cm deep gap; thesis terrains
span 6 cm and stay in [0, 1] (docs/dataset_schema.md, "Heights beyond the 6 cm scale").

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
from foothold_msgs_py.stance import STANCE_MIN_AIR_S  # noqa: F401  (re-exported: one rule)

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


# --------------------------------------------------------------------------------------------
# Stance and outcome (failure) label
#
# A foothold is one stance of one foot (foothold_msgs_py.stance, upstream of the recorder).
# Its outcome is a failure when the foothold itself went wrong, with one cause:
# - CAUSE_GAP: at the stance's lift-off (its last loaded sample, where the slip label ends)
#   the ball centre lies more than one ball radius below the local support height: the
#   ball sank into a gap, a trench or a pit. The local support
#   height is taken on both sides of the ball (the highest of, over GAP_DIRECTIONS / 2 axes
#   through the ball, the lower of the two sides' highest terrain within GAP_SEARCH_RADIUS_M),
#   so a foot at the bottom of a stair riser (one side high) stands on supported ground.
# - CAUSE_EDGE_SLIP: a heavy slip (is_heavy_slip) of a foothold at an edge: the terrain
#   within the ball's support disc plus EDGE_DISC_MARGIN_M at touchdown spans more than
#   EDGE_HEIGHT_RANGE_M.
# - CAUSE_FALL: the run ended in a fall (FALL_STOP_REASONS) while this foot was in stance
#   (its stance reaches into the last FALL_WINDOW_S of the run), and a foothold of the run
#   failed (gap or edge slip) in the last swings: its stance ended within FAILURE_LOOKBACK_S
#   of the run's end.
# - CAUSE_GAIT: the same fall with no foothold failure in the last swings: the gait's own
#   failure, recorded as the cause but not a failure of the foothold (failure False).

FOOT_RADIUS_M = 0.025  # foothold_sim RobotParams.foot_radius_m (a test holds them equal)
GAP_SEARCH_RADIUS_M = 0.08  # sees both rims of gaps up to 16 cm wide around the ball
GAP_SEARCH_STEP_M = 0.01  # one terrain pixel
GAP_DIRECTIONS = 8  # 4 axes through the ball, 45 deg apart
EDGE_DISC_MARGIN_M = 0.015  # support disc of the ball plus this margin
EDGE_HEIGHT_RANGE_M = 0.03  # an edge: the disc spans more height than this
FALL_STOP_REASONS = ('roll_pitch', 'feet_in_air')  # foothold_supervisor.deviation reasons
# The supervisor ends a feet-in-air fall 0.5 s after the feet left; the trunk tips meanwhile.
FALL_WINDOW_S = 1.0
FAILURE_LOOKBACK_S = 2.8  # one nominal crawl cycle (GaitConfig: 4 x (0.4 + 0.3) s)
CAUSE_NONE = 'none'
CAUSE_GAP = 'gap'
CAUSE_EDGE_SLIP = 'edge_slip'
CAUSE_FALL = 'fall'
CAUSE_GAIT = 'gait'
# The dataset's failure_cause column stores the index into FAILURE_CAUSES (order fixed).
FAILURE_CAUSES = (CAUSE_NONE, CAUSE_GAP, CAUSE_EDGE_SLIP, CAUSE_FALL, CAUSE_GAIT)
FOOTHOLD_FAILURE_CAUSES = (CAUSE_GAP, CAUSE_EDGE_SLIP, CAUSE_FALL)  # failure = True


def _heights_at(heights_m: np.ndarray, resolution_m: float, x_m, y_m) -> np.ndarray:
    """Bilinear terrain heights at world points (edge height beyond the terrain)."""
    row, col = world_to_pixel(np.shape(heights_m), resolution_m, x_m, y_m)
    return sample_heights(heights_m, row, col, EDGE_NEAREST, np.float64)


def local_support_height(
    heights_m: np.ndarray, resolution_m: float, xy_m: np.ndarray
) -> np.ndarray:
    """(N,) the height the ball at each xy (N, 2) is supported by from both sides (m)."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    radii = np.arange(0.0, GAP_SEARCH_RADIUS_M + 1e-9, GAP_SEARCH_STEP_M)
    angles = np.arange(GAP_DIRECTIONS) * (2.0 * np.pi / GAP_DIRECTIONS)
    dx = np.cos(angles)[:, None] * radii[None, :]  # (D, R)
    dy = np.sin(angles)[:, None] * radii[None, :]
    x = xy[:, 0, None, None] + dx[None]
    y = xy[:, 1, None, None] + dy[None]
    side_max = _heights_at(heights_m, resolution_m, x, y).max(axis=2)  # (N, D)
    half = GAP_DIRECTIONS // 2
    both_sides = np.minimum(side_max[:, :half], side_max[:, half:])  # (N, D / 2)
    return both_sides.max(axis=1)


def ball_in_gap(heights_m: np.ndarray, resolution_m: float, centres_m: np.ndarray) -> np.ndarray:
    """(N,) True where a ball centre (N, 3) lies more than a ball radius below its support."""
    centres = np.asarray(centres_m, dtype=np.float64).reshape(-1, 3)
    out = np.zeros(centres.shape[0], dtype=bool)
    finite = np.isfinite(centres).all(axis=1)
    if finite.any():
        support = local_support_height(heights_m, resolution_m, centres[finite, :2])
        out[finite] = centres[finite, 2] < support - FOOT_RADIUS_M
    return out


def at_edge(heights_m: np.ndarray, resolution_m: float, xy_m: np.ndarray) -> np.ndarray:
    """(N,) True where the terrain under the ball's support disc (plus margin) at xy (N, 2)
    spans more than EDGE_HEIGHT_RANGE_M."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    out = np.zeros(xy.shape[0], dtype=bool)
    finite = np.isfinite(xy).all(axis=1)
    if not finite.any():
        return out
    reach = FOOT_RADIUS_M + EDGE_DISC_MARGIN_M
    steps = np.arange(-reach, reach + 1e-9, GAP_SEARCH_STEP_M)
    dx, dy = np.meshgrid(steps, steps)
    inside = np.hypot(dx, dy) <= reach + 1e-9
    dx, dy = dx[inside], dy[inside]
    points = xy[finite]
    h = _heights_at(heights_m, resolution_m, points[:, 0, None] + dx, points[:, 1, None] + dy)
    out[finite] = (h.max(axis=1) - h.min(axis=1)) > EDGE_HEIGHT_RANGE_M
    return out


def failure_causes(
    in_gap: np.ndarray,
    edge_heavy_slip: np.ndarray,
    stance_end_s: np.ndarray,
    run_end_s: float,
    stop_reason: str,
) -> np.ndarray:
    """(N,) index into FAILURE_CAUSES of each foothold of one run (rules above)."""
    in_gap = np.asarray(in_gap, dtype=bool)
    edge = np.asarray(edge_heavy_slip, dtype=bool) & ~in_gap
    cause = np.zeros(in_gap.shape[0], dtype=np.uint8)
    cause[in_gap] = FAILURE_CAUSES.index(CAUSE_GAP)
    cause[edge] = FAILURE_CAUSES.index(CAUSE_EDGE_SLIP)
    if stop_reason not in FALL_STOP_REASONS or not np.isfinite(run_end_s):
        return cause
    end = np.nan_to_num(np.asarray(stance_end_s, dtype=np.float64), nan=-np.inf)
    in_stance = (end >= run_end_s - FALL_WINDOW_S) & (cause == 0)
    recent = (in_gap | edge) & (end >= run_end_s - FAILURE_LOOKBACK_S)
    fall_cause = CAUSE_FALL if recent.any() else CAUSE_GAIT
    cause[in_stance] = FAILURE_CAUSES.index(fall_cause)
    return cause


def is_failure(cause_codes: np.ndarray) -> np.ndarray:
    """(N,) True where the cause is a failure of the foothold (FOOTHOLD_FAILURE_CAUSES)."""
    codes = [FAILURE_CAUSES.index(c) for c in FOOTHOLD_FAILURE_CAUSES]
    return np.isin(np.asarray(cause_codes), codes)
