"""Per-foothold labels and geometry of one recording, computed for all footholds at once."""

from __future__ import annotations

import numpy as np

from foothold_learning.contract import loaded_bounds, slip_between
from foothold_learning.dataset.build_config import (
    FOOT_CODES,
    FOOT_NAMES,
    PATCH_CENTRE_FOOT,
    DatasetConfig,
)
from foothold_learning.dataset.filters import run_filter_flags
from foothold_learning.dataset.heightmap import dataset_patches
from foothold_learning.errors import DatasetError
from foothold_recorder.recording import Recording


def quaternion_yaw(xyzw: np.ndarray) -> np.ndarray:
    """Yaw (rad, about world z) of (N, 4) quaternions x, y, z, w (ZYX Euler convention)."""
    x, y, z, w = xyzw[:, 0], xyzw[:, 1], xyzw[:, 2], xyzw[:, 3]
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def wrap_angle(angle_rad: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (angle_rad + np.pi) % (2.0 * np.pi) - np.pi


def run_rows(
    recording: Recording, terrain: object, config: DatasetConfig, run_id: str
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Dataset rows of one run: (columns, path columns of all stance samples).

    Two labels, between the same loaded samples (contract.loaded_bounds): `slip_m` of the
    contact point and `foot_slip_m` of the ball centre (NaN where the recording has none).
    The patch is centred on the ball centre (config.patch_centre 'foot', falling back to the
    contact point for footholds without one) or on the contact point ('contact').
    Column `path_start` is relative to this run's first path sample; the writer offsets it.
    """
    footholds = recording.footholds
    n = len(footholds)
    lengths = np.array([f.n_samples for f in footholds], dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
    if n:
        positions = np.concatenate([f.foot_position for f in footholds])
        times = np.concatenate([f.timestamps for f in footholds])
        forces = np.concatenate([f.force_profile for f in footholds])
        centres = np.concatenate(
            [
                f.foot_centre if f.foot_centre is not None else np.full((f.n_samples, 3), np.nan)
                for f in footholds
            ]
        )
    else:
        positions, times, forces = np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3))
        centres = np.zeros((0, 3))
    has_centre = np.array([f.foot_centre is not None for f in footholds], dtype=bool)
    has = lengths > 0
    # A NaN row after the samples stands in for the touchdown/lift-off of empty footholds.
    pad = positions.shape[0]
    padded_positions = np.vstack([positions, np.full((1, 3), np.nan)])
    padded_times = np.append(times, np.nan)
    first, last = loaded_bounds(forces, starts, lengths, config.loaded_contact_force_n)
    first, last = np.where(has, first, pad), np.where(has, last, pad)
    p0, p1 = padded_positions[first], padded_positions[last]
    t0, t1 = padded_times[first], padded_times[last]
    slip = slip_between(padded_positions, first, last)
    padded_centres = np.vstack([centres, np.full((1, 3), np.nan)])
    c0, c1 = padded_centres[first], padded_centres[last]
    foot_slip = slip_between(padded_centres, first, last)
    distance = np.linalg.norm(positions - np.repeat(p0, lengths, axis=0), axis=1)
    max_displacement = np.full(n, np.nan)
    if has.any():
        max_displacement[has] = np.maximum.reduceat(distance, starts[has])
    quaternion = _body_quaternion_at(recording, t0)
    others = other_feet_at(footholds, t0)
    yaw = quaternion_yaw(quaternion)
    delta = p1 - p0
    direction = wrap_angle(np.arctan2(delta[:, 1], delta[:, 0]) - yaw)
    duration = t1 - t0
    finite = np.isfinite(slip) & np.isfinite(max_displacement) & np.isfinite(yaw)
    # after_slip: a heavy slip under either label disturbs the footholds after it.
    flags = run_filter_flags(np.fmax(slip, foot_slip), duration, lengths, finite, config)
    on_ball = has_centre[:, None] if config.patch_centre == PATCH_CENTRE_FOOT else False
    centre, heading = np.nan_to_num(np.where(on_ball, c0, p0)), np.nan_to_num(yaw)
    patches = dataset_patches(terrain, centre[:, :2], heading, config)
    columns = {
        'heightmap': patches.heightmap,
        'heightmap_raw_m': patches.heightmap_raw_m,
        'slip_m': slip,
        'foot_slip_m': foot_slip,
        'has_foot_centre': has_centre,
        'max_displacement_m': max_displacement,
        'slip_direction_body_rad': direction,
        'filter_flags': flags,
        'run_id': np.full(n, run_id, dtype=object),
        'terrain_id': np.full(n, recording.meta.terrain_id, dtype=object),
        'foot_id': np.array([FOOT_CODES[f.foot_id] for f in footholds], dtype=np.uint8),
        'foothold_index': np.array([f.index for f in footholds], dtype=np.int64),
        'body_quaternion': quaternion,
        'body_yaw_rad': yaw,
        'touchdown_position_m': p0,
        'liftoff_position_m': p1,
        'foot_touchdown_position_m': c0,
        'foot_liftoff_position_m': c1,
        'other_feet_position_m': others,
        'patch_centre_m': centre,
        'patch_heading_rad': heading,
        'touchdown_time_s': t0,
        'stance_duration_s': duration,
        'path_start': starts,
        'path_length': lengths,
    }
    paths = {
        'position_m': positions,
        'foot_centre_m': centres,
        'time_s': times - np.repeat(t0, lengths),
    }
    return columns, paths


def other_feet_at(footholds: list, times_s: np.ndarray) -> np.ndarray:
    """(N, 3, 3) last known ball centre of each other foot at each foothold's time.

    Per foot, the stance samples of all its footholds sorted by time, the ball centre (the
    contact point for footholds recorded without one); the sample at or before the time.
    Other feet in foot-id order without the foothold's own foot; NaN where a foot has no
    sample yet (or the time is NaN).
    """
    n = len(footholds)
    known = {}
    for code, name in enumerate(FOOT_NAMES):
        own = [f for f in footholds if f.foot_id == name and f.n_samples]
        if own:
            times = np.concatenate([f.timestamps for f in own])
            points = np.concatenate(
                [f.foot_centre if f.foot_centre is not None else f.foot_position for f in own]
            )
            order = np.argsort(times, kind='stable')
            known[code] = (times[order], points[order])
    out = np.full((n, len(FOOT_NAMES), 3), np.nan)
    times_s = np.asarray(times_s, dtype=np.float64)
    ok = np.isfinite(times_s)
    for code, (times, points) in known.items():
        index = np.searchsorted(times, np.where(ok, times_s, -np.inf), side='right') - 1
        found = ok & (index >= 0)
        out[found, code] = points[index[found]]
    own = np.array([FOOT_CODES[f.foot_id] for f in footholds], dtype=np.int64)
    keep = np.array([[k for k in range(len(FOOT_NAMES)) if k != i] for i in range(4)])
    return np.take_along_axis(out, keep[own][:, :, None], axis=1) if n else out[:, :3]


def _body_quaternion_at(recording: Recording, times_s: np.ndarray) -> np.ndarray:
    """Body quaternion (N, 4) of the last global sample at or before each time."""
    track = recording.global_track
    if track.timestamps.shape[0] == 0:
        if times_s.shape[0] == 0:
            return np.zeros((0, 4))
        raise DatasetError(f'recording {recording.key} has footholds but no global samples')
    index = np.searchsorted(track.timestamps, np.nan_to_num(times_s), side='right') - 1
    return track.body_quaternion[np.clip(index, 0, track.timestamps.shape[0] - 1)]
