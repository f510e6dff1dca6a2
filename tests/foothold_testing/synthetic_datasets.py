"""Synthetic datasets (docs/architecture.md contract) with a planted, directional slip signal.

For tests, benchmarks and demos only, never for results. Each patch is smooth noise plus one
straight step edge at a random distance and angle. Slip is high only when the edge is *in
front* of the foot (patch columns > 10 are the walking direction) and its high side is beyond
it, i.e. the foot lands at the foot of a step up; a mirrored step behind gives little slip.
The 5 isotropic SVR features cannot tell the two apart, a CNN can. Rows flagged by a filter
get random labels, so filtering visibly matters.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
from scipy import ndimage

from foothold_learning.contract import HEAVY_SLIP_BOUNDARY_M as HEAVY_SLIP_M
from foothold_learning.contract import HEIGHTMAP_SCALE_M, normalise_patches
from foothold_learning.dataset.reader import CENTER_PX, FILTER_NAMES, GROUP, PATCH_SIZE_PX

SCALE_M = HEIGHTMAP_SCALE_M
FIRST_LAST_N = 4  # thesis 2.2.1
SHORT_RUN_N = 10  # thesis 2.2.1
BUILDER_VERSION = 'synthetic-1'
STATE_SCHEMA_VERSION = 3  # the dataset schema that has other_feet_position_m


@dataclass(frozen=True)
class SyntheticConfig:
    """Size and signal of a synthetic dataset."""

    n_terrains: int = 3
    runs_per_terrain: int = 12
    footholds_per_run: tuple[int, int] = (6, 120)  # uniform range, some runs are short
    noise_m: float = 0.003  # std of the smooth height noise
    slip_noise_m: float = 0.004  # label noise, half-normal
    base_slip_m: float = 0.004
    edge_slip_m: float = 0.06  # extra slip at a full-height step right in front
    edge_decay_px: float = 3.0
    p_after_slip: float = 0.05
    p_short_touchdown: float = 0.02
    seed: int = 0
    # Robot state (schema 3 columns): with it, feet on the low side of a rolled trunk
    # (left feet at roll > state_roll_rad, right feet at roll < -state_roll_rad) slip by
    # state_slip_m more, a signal the patch alone cannot show.
    with_state: bool = False
    state_slip_m: float = 0.04
    state_roll_rad: float = 0.08


# A standing crawl in the body frame (x forward, y left; m): LF, RF, LH, RH.
STANCE_BODY_M = np.array([[0.3, 0.2], [0.3, -0.2], [-0.3, 0.2], [-0.3, -0.2]])
STANCE_NOISE_M = 0.03
MAX_ROLL_RAD, MAX_PITCH_RAD = 0.2, 0.1


def _quaternions(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(N, 4) x y z w of ZYX Euler angles."""
    cr, sr, cp, sp = np.cos(roll / 2), np.sin(roll / 2), np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.column_stack(
        (
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        )
    )


def _state_columns(columns: dict, cfg: SyntheticConfig) -> dict[str, np.ndarray]:
    """Body orientation and the four feet of a noisy crawl stance; adds the planted slip."""
    rng = np.random.default_rng(cfg.seed + 1)  # its own stream: the patch columns stay as they are
    n, foot = len(columns['slip_m']), columns['foot_id'].astype(np.int64)
    roll = rng.uniform(-MAX_ROLL_RAD, MAX_ROLL_RAD, n)
    pitch = rng.uniform(-MAX_PITCH_RAD, MAX_PITCH_RAD, n)
    yaw = columns['body_yaw_rad'].astype(np.float64)
    body = STANCE_BODY_M[None] + rng.normal(0.0, STANCE_NOISE_M, (n, 4, 2))
    cos, sin = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    centre = rng.uniform(-9.0, 9.0, (n, 2))
    world = np.zeros((n, 4, 3))
    world[..., 0] = centre[:, :1] + cos * body[..., 0] - sin * body[..., 1]
    world[..., 1] = centre[:, 1:] + sin * body[..., 0] + cos * body[..., 1]
    world[..., 2] = rng.uniform(0.0, 0.03, (n, 1)) + 0.025
    order = np.array([[k for k in range(4) if k != i] for i in range(4)])
    left = (foot == 0) | (foot == 2)
    low_side = np.where(left, roll > cfg.state_roll_rad, roll < -cfg.state_roll_rad)
    slip = (
        columns['slip_m'] + np.where(columns['filter_flags'] == 0, low_side, 0) * cfg.state_slip_m
    )
    own = world[np.arange(n), foot]
    # heavy slips go backwards (the step up in front pushes the ball back), the rest anywhere
    heavy = slip > HEAVY_SLIP_M
    direction = np.where(heavy, np.pi + rng.normal(0.0, 0.3, n), rng.uniform(-np.pi, np.pi, n))
    return {
        'slip_m': slip.astype(np.float32),
        'slip_direction_body_rad': ((direction + np.pi) % (2 * np.pi) - np.pi).astype(np.float32),
        'body_quaternion': _quaternions(roll, pitch, yaw).astype(np.float32),
        'foot_touchdown_position_m': own.astype(np.float32),
        'touchdown_position_m': (own - (0.0, 0.0, 0.025)).astype(np.float32),
        'other_feet_position_m': np.take_along_axis(world, order[foot][:, :, None], axis=1).astype(
            np.float32
        ),
    }


def _patches(n: int, cfg: SyntheticConfig, rng: np.random.Generator):
    """(n, 20, 20) relative heights in metres and the planted slip."""
    rows, cols = np.mgrid[0:PATCH_SIZE_PX, 0:PATCH_SIZE_PX] - CENTER_PX
    angle = rng.uniform(-np.pi / 4, np.pi / 4, n)
    behind = rng.random(n) < 0.5  # edge normal points forward (False) or backward (True)
    normal_x = np.where(behind, -1.0, 1.0) * np.cos(angle)
    normal_y = np.sin(angle)
    distance = rng.uniform(1.0, 9.0, n)  # px from the centre to the edge
    step_up = rng.random(n) < 0.75  # high side beyond the edge (else: step down)
    height = rng.uniform(0.005, SCALE_M, n)
    across = normal_x[:, None, None] * cols + normal_y[:, None, None] * rows
    beyond = across > distance[:, None, None]
    step = np.where(step_up[:, None, None], beyond, ~beyond) * height[:, None, None]
    noise = ndimage.gaussian_filter(
        rng.normal(0.0, 1.0, (n, PATCH_SIZE_PX, PATCH_SIZE_PX)), sigma=(0, 2, 2)
    )
    noise *= cfg.noise_m / max(noise.std(), 1e-12)
    heights = step + noise
    danger = (~behind) & step_up
    slip = (
        cfg.base_slip_m
        + danger
        * cfg.edge_slip_m
        * (height / SCALE_M)
        * np.exp(-(distance - 1.0) / cfg.edge_decay_px)
        + np.abs(rng.normal(0.0, cfg.slip_noise_m, n))
    )
    return heights, slip


def make_synthetic(cfg: SyntheticConfig = SyntheticConfig()) -> dict[str, np.ndarray]:
    """All contract columns as arrays (rows grouped by run)."""
    rng = np.random.default_rng(cfg.seed)
    run_ids, terrain_ids, flags = [], [], []
    for t in range(cfg.n_terrains):
        for r in range(cfg.runs_per_terrain):
            n = int(rng.integers(cfg.footholds_per_run[0], cfg.footholds_per_run[1] + 1))
            bits = np.zeros(n, dtype=np.uint8)
            bits[:FIRST_LAST_N] |= 1
            bits[-FIRST_LAST_N:] |= 1
            if n < SHORT_RUN_N:
                bits |= 2
            bits[rng.random(n) < cfg.p_after_slip] |= 4
            bits[rng.random(n) < cfg.p_short_touchdown] |= 8
            run_ids += [f'terrain{t:02d}_run{r:03d}'] * n
            terrain_ids += [f'terrain{t:02d}'] * n
            flags.append(bits)
    flags = np.concatenate(flags)
    n = flags.size
    relative, slip = _patches(n, cfg, rng)
    flagged = flags != 0
    slip[flagged] = rng.uniform(0.0, 0.08, int(flagged.sum()))  # filtered rows are junk
    raw = relative + rng.uniform(0.0, 0.03, n)[:, None, None]
    columns = {
        'heightmap': normalise_patches(raw, SCALE_M),
        'heightmap_raw_m': raw.astype(np.float32),
        'slip_m': slip.astype(np.float32),
        'filter_flags': flags,
        'run_id': np.asarray(run_ids),
        'terrain_id': np.asarray(terrain_ids),
        'foot_id': (np.arange(n) % 4).astype(np.uint8),
        'body_yaw_rad': rng.uniform(-np.pi, np.pi, n).astype(np.float32),
        'touchdown_position_m': rng.uniform(-9.0, 9.0, (n, 3)).astype(np.float32),
    }
    if cfg.with_state:
        columns.update(_state_columns(columns, cfg))
    return columns


def write_synthetic(path: str | Path, cfg: SyntheticConfig = SyntheticConfig()) -> Path:
    """Write a synthetic dataset file exactly as the contract lays it out."""
    columns = make_synthetic(cfg)
    strings = h5py.string_dtype('utf-8')
    with h5py.File(path, 'w') as handle:
        handle.attrs['builder_version'] = BUILDER_VERSION
        if cfg.with_state:
            handle.attrs['schema_version'] = STATE_SCHEMA_VERSION
        group = handle.create_group(GROUP)
        for name, values in columns.items():
            if name in ('run_id', 'terrain_id'):
                group.create_dataset(name, data=values.astype(object), dtype=strings)
            else:
                group.create_dataset(name, data=values)
        group['heightmap'].attrs['heightmap_scale_m'] = SCALE_M
        group['filter_flags'].attrs['filter_names'] = list(FILTER_NAMES)
    return Path(path)


def synthetic_terrain(size_px: int = 257, seed: int = 0, max_height_m: float = SCALE_M):
    """A thesis-like terrain (2.1.1): two blurred noise layers plus a thresholded step layer."""
    rng = np.random.default_rng(seed)
    low = ndimage.gaussian_filter(rng.normal(size=(size_px, size_px)), 40, mode='wrap')
    high = ndimage.gaussian_filter(rng.normal(size=(size_px, size_px)), 3, mode='wrap')
    steps = ndimage.gaussian_filter(rng.normal(size=(size_px, size_px)), 25, mode='wrap') > 0
    heights = low / low.std() * 0.2 + high / high.std() * 0.05 + steps * 1.0
    heights -= heights.min()
    return (heights / heights.max() * max_height_m).astype(np.float32)
