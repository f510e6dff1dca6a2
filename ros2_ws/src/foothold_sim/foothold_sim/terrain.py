"""Rough-terrain height images: generation (thesis 2.1.1), the world<->pixel frame, lookups.

Plain Python (numpy, OpenCV), no pybullet: the dataset builder imports this module too.
Files are read and written by `foothold_sim.terrain_io` (re-exported here as
`save_terrain` / `load_terrain`); `docs/terrain_format.md` describes the format.

World frame (docs/architecture.md): the terrain centre is the world origin and
`heights_m[row, col]` is the height at `x = (col - (W - 1) / 2) * resolution_m`,
`y = (row - (H - 1) / 2) * resolution_m`; rows go along +y, columns along +x.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from foothold_sim.errors import TerrainConfigError
from foothold_sim.terrain_families import (
    FAMILY_THESIS,
    FamilyConfig,
    check_fits,
    family_to_dict,
)

# Heights are stored as 16-bit counts; generated terrains are quantised to exactly the values a
# saved-and-loaded copy has, so the simulator and the dataset builder see identical heights.
HEIGHT_COUNTS_MAX = 65535  # uint16 PNG full scale
MAX_STEP_M = 0.3  # steps above this are walls for a 0.34 m tall crawl, not terrain
# 82 m at 1 cm; the float32 heights alone are 270 MB (100000 px was a MemoryError traceback)
MAX_SIZE_PX = 8193
MAX_SLOPE_DEG = 30.0  # beyond friction 0.8's limit with margin (atan 0.8 = 39 deg)


@dataclass(frozen=True)
class TerrainConfig:
    """Parameters of one generated terrain (thesis 2.1.1 and 3.1.2); units in the names."""

    size_px: int = 2049  # square image side, thesis 3.1.2 (2049 x 2049, 20 x 20 m)
    resolution_m: float = 0.01  # 1 px = 1 cm, thesis 2.1.1
    max_height_m: float = 0.06  # maximal height deviation 6 cm, thesis 2.1.1
    # The thesis names the method (noise + Gaussian blurs of different radii, plus a blurred
    # noise thresholded into a constant step) but not the radii or weights; these are our
    # choice: low frequency ~ body-size undulation, high frequency ~ foot-size bumps, steps in
    # patches of tens of centimetres (compare thesis figure 2.2).
    low_freq_sigma_px: float = 40.0  # Gaussian sigma of the low-frequency layer
    high_freq_sigma_px: float = 3.0  # Gaussian sigma of the high-frequency layer
    step_sigma_px: float = 30.0  # Gaussian sigma of the noise that is thresholded into steps
    low_freq_weight: float = 0.45  # share of the height range before the final rescale
    high_freq_weight: float = 0.20  # share of the height range before the final rescale
    step_height_weight: float = 0.35  # step height as share of the range before rescale
    step_threshold_std: float = 0.5  # step where the blurred noise > this many std (~31 % up)
    # Difficulty (thesis Outlook 5.1): None keeps the thesis terrain above, bit for bit. A step
    # height makes the thresholded layer exactly this tall on top of the rough layers (which
    # keep their share of max_height_m); a slope tilts the whole terrain, rising along +x.
    step_height_m: float | None = None
    slope_deg: float = 0.0

    def validate(self) -> None:
        """Raise TerrainConfigError when a value cannot give a valid terrain."""
        problems = []
        if not 3 <= self.size_px <= MAX_SIZE_PX:
            problems.append(f'size_px={self.size_px} must be in [3, {MAX_SIZE_PX}]')
        if self.resolution_m <= 0.0:
            problems.append(f'resolution_m={self.resolution_m} must be > 0')
        if self.max_height_m <= 0.0:
            problems.append(f'max_height_m={self.max_height_m} must be > 0')
        for name in ('low_freq_sigma_px', 'high_freq_sigma_px', 'step_sigma_px'):
            if getattr(self, name) <= 0.0:
                problems.append(f'{name}={getattr(self, name)} must be > 0')
        if self.step_height_m is not None and not 0.0 < self.step_height_m <= MAX_STEP_M:
            problems.append(f'step_height_m={self.step_height_m} must be in (0, {MAX_STEP_M}]')
        if not 0.0 <= self.slope_deg <= MAX_SLOPE_DEG:
            problems.append(f'slope_deg={self.slope_deg} must be in [0, {MAX_SLOPE_DEG}]')
        weights = (self.low_freq_weight, self.high_freq_weight, self.step_height_weight)
        if min(weights) < 0.0 or sum(weights) <= 0.0:
            problems.append(f'layer weights {weights} must be >= 0 with a positive sum')
        if problems:
            raise TerrainConfigError(
                'invalid TerrainConfig: ' + '; '.join(problems) + '. Fix these fields.'
            )


@dataclass(frozen=True, eq=False)
class Terrain:
    """A height image in metres, `heights_m[row, col]`, with its world-frame convention."""

    terrain_id: str
    heights_m: np.ndarray  # float32 (H, W), read-only
    resolution_m: float
    seed: int | None = None
    config: TerrainConfig | None = None
    # None: the thesis family (config above); else a foothold_sim.terrain_families config
    family: FamilyConfig | None = None
    _origin_px: tuple[float, float] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        """Freeze the height array and cache the pixel coordinates of the world origin."""
        heights = np.ascontiguousarray(self.heights_m, dtype=np.float32)
        if heights.ndim != 2 or min(heights.shape) < 2:
            raise TerrainConfigError(
                f'heights_m must be a 2-D array of at least 2 x 2, got shape {heights.shape}'
            )
        if not np.all(np.isfinite(heights)):
            raise TerrainConfigError('heights_m contains NaN or inf; give finite heights')
        heights.setflags(write=False)
        object.__setattr__(self, 'heights_m', heights)
        rows, cols = heights.shape
        object.__setattr__(self, '_origin_px', ((rows - 1) / 2.0, (cols - 1) / 2.0))

    @property
    def slope_deg(self) -> float:
        """Tilt of the whole terrain along +x (deg, uphill for heading 0); 0 when unknown."""
        return 0.0 if self.config is None else float(self.config.slope_deg)

    @property
    def step_height_m(self) -> float | None:
        """Height of the thresholded steps (m), or None for the thesis mix of layers."""
        return None if self.config is None else self.config.step_height_m

    @property
    def family_name(self) -> str:
        """'thesis', 'stones', 'gaps' or 'stairs' (foothold_sim.terrain_families)."""
        return FAMILY_THESIS if self.family is None else self.family.FAMILY

    @property
    def family_level(self) -> int | None:
        """Ladder level of the family (1 = easiest), or None off the ladder and for thesis."""
        return None if self.family is None else self.family.level

    @property
    def family_label(self) -> str:
        """Family and difficulty in a few words, e.g. 'stones L3 gap 6 cm' or 'thesis'."""
        return family_to_dict(self.family)['label']

    @property
    def difficulty_label(self) -> str:
        """What tools name a terrain's difficulty by: the family label of a family terrain,
        else the thesis terrain's slope and steps ('slope 0 deg, thesis steps')."""
        if self.family is not None:
            return self.family_label
        step = 'thesis steps' if self.step_height_m is None else f'step {self.step_height_m:.2f} m'
        return f'slope {self.slope_deg:g} deg, {step}'

    @classmethod
    def flat(
        cls,
        size_px: int = 513,
        resolution_m: float = 0.01,
        height_m: float = 0.0,
        terrain_id: str = 'flat',
    ) -> Terrain:
        """Make a flat terrain (all pixels at `height_m`), e.g. for gait tests."""
        heights = np.full((size_px, size_px), height_m, dtype=np.float32)
        return cls(terrain_id=terrain_id, heights_m=heights, resolution_m=resolution_m)

    @property
    def shape_px(self) -> tuple[int, int]:
        """(rows, cols) = (H, W) of the height image."""
        return self.heights_m.shape

    @property
    def extent_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the pixel centres in the world frame."""
        rows, cols = self.heights_m.shape
        half_x = (cols - 1) / 2.0 * self.resolution_m
        half_y = (rows - 1) / 2.0 * self.resolution_m
        return (-half_x, half_x, -half_y, half_y)

    def world_to_pixel(
        self, x_m: npt.ArrayLike, y_m: npt.ArrayLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """Fractional (row, col) of world point(s) (x, y); scalars or arrays."""
        row0, col0 = self._origin_px
        row = np.asarray(y_m, dtype=np.float64) / self.resolution_m + row0
        col = np.asarray(x_m, dtype=np.float64) / self.resolution_m + col0
        return row, col

    def pixel_to_world(
        self, row: npt.ArrayLike, col: npt.ArrayLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """World (x, y) of (fractional) pixel coordinates (row, col); scalars or arrays."""
        row0, col0 = self._origin_px
        x = (np.asarray(col, dtype=np.float64) - col0) * self.resolution_m
        y = (np.asarray(row, dtype=np.float64) - row0) * self.resolution_m
        return x, y

    def height_at(self, x_m: npt.ArrayLike, y_m: npt.ArrayLike) -> float | np.ndarray:
        """Bilinearly interpolated height (m) at world (x, y); points outside take the edge."""
        row, col = self.world_to_pixel(x_m, y_m)
        rows, cols = self.heights_m.shape
        row = np.clip(row, 0.0, rows - 1.0)
        col = np.clip(col, 0.0, cols - 1.0)
        r0 = np.minimum(np.floor(row).astype(np.intp), rows - 2)
        c0 = np.minimum(np.floor(col).astype(np.intp), cols - 2)
        fr = row - r0
        fc = col - c0
        h = self.heights_m
        top = h[r0, c0] * (1.0 - fc) + h[r0, c0 + 1] * fc
        bottom = h[r0 + 1, c0] * (1.0 - fc) + h[r0 + 1, c0 + 1] * fc
        value = top * (1.0 - fr) + bottom * fr
        return float(value) if np.ndim(value) == 0 else value

    def height_at_point(self, x_m: float, y_m: float) -> float:
        """height_at() of one point in plain Python, for the simulator's per-state checks:
        ~1.5 us against ~12 us through numpy (measured on this machine)."""
        row0, col0 = self._origin_px
        rows, cols = self.heights_m.shape
        row = min(max(y_m / self.resolution_m + row0, 0.0), rows - 1.0)
        col = min(max(x_m / self.resolution_m + col0, 0.0), cols - 1.0)
        r0 = min(math.floor(row), rows - 2)
        c0 = min(math.floor(col), cols - 2)
        fr = row - r0
        fc = col - c0
        h = self.heights_m
        top = float(h[r0, c0]) * (1.0 - fc) + float(h[r0, c0 + 1]) * fc
        bottom = float(h[r0 + 1, c0]) * (1.0 - fc) + float(h[r0 + 1, c0 + 1]) * fc
        return top * (1.0 - fr) + bottom * fr

    def contains(self, x_m: float, y_m: float, margin_m: float = 0.0) -> bool:
        """True when (x, y) lies inside the extent shrunk by `margin_m`."""
        x_min, x_max, y_min, y_max = self.extent_m
        return (
            x_min + margin_m <= x_m <= x_max - margin_m
            and y_min + margin_m <= y_m <= y_max - margin_m
        )


def decode_heights(counts: np.ndarray, offset_m: float, scale_m_per_count: float) -> np.ndarray:
    """Heights in metres from 16-bit counts: `offset_m + scale_m_per_count * count` (float32)."""
    return (counts.astype(np.float64) * scale_m_per_count + offset_m).astype(np.float32)


def encode_heights(heights_m: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Quantise heights to uint16 over their own [min, max]; returns (counts, offset, scale)."""
    offset_m = float(np.min(heights_m))
    span_m = float(np.max(heights_m)) - offset_m
    scale = span_m / HEIGHT_COUNTS_MAX if span_m > 0.0 else 0.0
    if scale == 0.0:
        return np.zeros(heights_m.shape, np.uint16), offset_m, 0.0
    counts = np.rint((heights_m.astype(np.float64) - offset_m) / scale)
    return np.clip(counts, 0, HEIGHT_COUNTS_MAX).astype(np.uint16), offset_m, scale


def _blurred_noise(rng: np.random.Generator, size_px: int, sigma_px: float) -> np.ndarray:
    """White Gaussian noise blurred with a Gaussian of `sigma_px`, normalised to unit std."""
    noise = rng.standard_normal((size_px, size_px), dtype=np.float32)
    blurred = cv2.GaussianBlur(noise, (0, 0), sigma_px, borderType=cv2.BORDER_REFLECT)
    blurred -= blurred.mean()
    return blurred / max(float(blurred.std()), 1e-12)


def _unit_range(layer: np.ndarray) -> np.ndarray:
    """Min-max normalise a layer to [0, 1]."""
    span = float(layer.max() - layer.min())
    return (layer - layer.min()) / span if span > 0.0 else np.zeros_like(layer)


def _difficult_heights(
    config: TerrainConfig, low: np.ndarray, high: np.ndarray, step: np.ndarray
) -> np.ndarray:
    """Heights (float64, min 0) of a terrain with an explicit step height and/or a slope."""
    weights = config.low_freq_weight + config.high_freq_weight + config.step_height_weight
    rough_share = (config.low_freq_weight + config.high_freq_weight) / weights
    rough = _unit_range(config.low_freq_weight * low + config.high_freq_weight * high)
    if config.step_height_m is None:
        total = (
            _unit_range(
                config.low_freq_weight * low
                + config.high_freq_weight * high
                + config.step_height_weight * step
            )
            * config.max_height_m
        )
    else:
        total = (
            rough.astype(np.float64) * config.max_height_m * rough_share
            + step * config.step_height_m
        )
    size = config.size_px
    x_m = (np.arange(size, dtype=np.float64) - (size - 1) / 2.0) * config.resolution_m
    total = total + np.tan(np.radians(config.slope_deg)) * x_m[np.newaxis, :]
    return total - total.min()


def generate_terrain(
    config: TerrainConfig,
    seed: int,
    terrain_id: str = 'terrain_000',
    family: FamilyConfig | None = None,
) -> Terrain:
    """Generate a terrain (thesis 2.1.1): two blurred-noise layers plus a thresholded step.

    The sum is rescaled to [0, max_height_m] and quantised to the 16-bit grid of the file
    format, so `load_terrain(save_terrain(t))` returns exactly `t.heights_m`. A `family`
    (foothold_sim.terrain_families) replaces the thesis layers by its own pattern; `config`
    then gives only the size and resolution.
    """
    config.validate()
    if family is None:
        counts, span_m = _thesis_counts(config, seed)
    else:
        check_family_fits(config, family)
        total = family.heights(np.random.default_rng(seed), config.size_px, config.resolution_m)
        total = total - total.min()
        span_m = float(total.max())  # > 0: every family has a depth or step of >= 1 cm
        counts = np.rint(total / span_m * HEIGHT_COUNTS_MAX).astype(np.uint16)
    # Same offset/scale as encode_heights derives from the float32 result: exact round trip.
    scale = float(np.float32(span_m)) / HEIGHT_COUNTS_MAX
    heights = decode_heights(counts, 0.0, scale)
    return Terrain(
        terrain_id=terrain_id,
        heights_m=heights,
        resolution_m=config.resolution_m,
        seed=int(seed),
        config=config,
        family=family,
    )


def _thesis_counts(config: TerrainConfig, seed: int) -> tuple[np.ndarray, float]:
    """16-bit counts and their height span (m) of a thesis terrain (with its difficulty)."""
    rng = np.random.default_rng(seed)
    size = config.size_px
    low = _unit_range(_blurred_noise(rng, size, config.low_freq_sigma_px))
    high = _unit_range(_blurred_noise(rng, size, config.high_freq_sigma_px))
    step = (_blurred_noise(rng, size, config.step_sigma_px) > config.step_threshold_std).astype(
        np.float32
    )
    total = (
        config.low_freq_weight * low
        + config.high_freq_weight * high
        + config.step_height_weight * step
    )
    if config.step_height_m is None and config.slope_deg == 0.0:
        counts = np.rint(_unit_range(total) * HEIGHT_COUNTS_MAX).astype(np.uint16)
        return counts, config.max_height_m
    total = _difficult_heights(config, low, high, step)
    span_m = float(total.max())
    return np.rint(total / span_m * HEIGHT_COUNTS_MAX).astype(np.uint16), span_m


def check_family_fits(config: TerrainConfig, family: FamilyConfig | None) -> None:
    """TerrainConfigError when a family cannot be generated with that size and resolution."""
    config.validate()
    if family is None:
        return
    if config.slope_deg != 0.0 or config.step_height_m is not None:
        raise TerrainConfigError(
            f'--slope-deg and --step-height-m belong to the thesis family, not to '
            f'{family.FAMILY}; leave them out'
        )
    check_fits(family, config.size_px, config.resolution_m)


def save_terrain(terrain: Terrain, out_dir: str | os.PathLike) -> Path:
    """Write `<id>.png`, `<id>.json` and `<id>_preview.png` (see foothold_sim.terrain_io)."""
    from foothold_sim.terrain_io import save_terrain as _save

    return _save(terrain, out_dir)


def load_terrain(path: str | os.PathLike) -> Terrain:
    """Load and validate a terrain from its .png or .json path (see foothold_sim.terrain_io)."""
    from foothold_sim.terrain_io import load_terrain as _load

    return _load(path)
