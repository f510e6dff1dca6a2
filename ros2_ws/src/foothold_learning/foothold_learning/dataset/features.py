"""Per-foothold labels and geometry of one recording, computed for all footholds at once."""

from __future__ import annotations

import numpy as np

from foothold_learning.contract import loaded_bounds, slip_between
from foothold_learning.dataset.config import FOOT_CODES, DatasetConfig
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


def run_rows(recording: Recording, terrain: object, config: DatasetConfig,
             run_id: str) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """Dataset rows of one run: (columns, path positions (M, 3), path times (M,)).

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
    else:
        positions, times, forces = np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3))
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
    distance = np.linalg.norm(positions - np.repeat(p0, lengths, axis=0), axis=1)
    max_displacement = np.full(n, np.nan)
    if has.any():
        max_displacement[has] = np.maximum.reduceat(distance, starts[has])
    quaternion = _body_quaternion_at(recording, t0)
    yaw = quaternion_yaw(quaternion)
    delta = p1 - p0
    direction = wrap_angle(np.arctan2(delta[:, 1], delta[:, 0]) - yaw)
    duration = t1 - t0
    finite = np.isfinite(slip) & np.isfinite(max_displacement) & np.isfinite(yaw)
    flags = run_filter_flags(slip, duration, lengths, finite, config)
    centre, heading = np.nan_to_num(p0), np.nan_to_num(yaw)
    patches = dataset_patches(terrain, centre[:, :2], heading, config)
    columns = {
        'heightmap': patches.heightmap,
        'heightmap_raw_m': patches.heightmap_raw_m,
        'slip_m': slip,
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
        'patch_centre_m': centre,
        'patch_heading_rad': heading,
        'touchdown_time_s': t0,
        'stance_duration_s': duration,
        'path_start': starts,
        'path_length': lengths,
    }
    path_time = times - np.repeat(t0, lengths)
    return columns, positions, path_time


def _body_quaternion_at(recording: Recording, times_s: np.ndarray) -> np.ndarray:
    """Body quaternion (N, 4) of the last global sample at or before each time."""
    track = recording.global_track
    if track.timestamps.shape[0] == 0:
        if times_s.shape[0] == 0:
            return np.zeros((0, 4))
        raise DatasetError(f'recording {recording.key} has footholds but no global samples')
    index = np.searchsorted(track.timestamps, np.nan_to_num(times_s), side='right') - 1
    return track.body_quaternion[np.clip(index, 0, track.timestamps.shape[0] - 1)]
