"""Dataset builder configuration and the constants of the dataset contract."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass

from foothold_learning import contract

# 1.1: label between loaded contacts; 1.2: ball-centre label, centre; 1.3: other feet
BUILDER_VERSION = '1.3.0'
# 2: foot_slip_m, has_foot_centre, foot_*_position_m, patch_centre_m; 3: other_feet_position_m
SCHEMA_VERSION = 3
FORMAT_NAME = 'foothold_dataset'
FILTER_NAMES = contract.FILTER_NAMES
FILTER_BITS = {name: 1 << i for i, name in enumerate(FILTER_NAMES)}
# Dataset foot codes (docs/architecture.md): 0 LF, 1 RF, 2 LH, 3 RH.
FOOT_NAMES = ('LF', 'RF', 'LH', 'RH')
FOOT_CODES = {name: code for code, name in enumerate(FOOT_NAMES)}
# Where the patch is centred (docs/dataset_schema.md): the ball centre at touchdown, which a
# planner chooses, or the loaded contact point at touchdown (thesis; jumps at step edges).
PATCH_CENTRE_FOOT = 'foot'
PATCH_CENTRE_CONTACT = 'contact'
PATCH_CENTRES = (PATCH_CENTRE_FOOT, PATCH_CENTRE_CONTACT)


@dataclass(frozen=True)
class DatasetConfig:
    """What the builder computes and how it filters; saved as JSON in every dataset file."""

    # Heightmap (thesis 3.1.6): a 40 x 40 px patch rotated by the body yaw, cropped to 20 x 20.
    # Defaults are the patch-and-label contract's (foothold_learning.contract).
    extract_size_px: int = contract.EXTRACT_SIZE_PX
    patch_size_px: int = contract.PATCH_SIZE_PX
    patch_pitch_m: float = contract.PIXEL_PITCH_M  # 1 px = 1 cm, the terrain resolution
    heightmap_scale_m: float = contract.HEIGHTMAP_SCALE_M
    # Filters (thesis 2.2.1).
    edge_footholds: int = 4  # first_last: the first and last 4 footholds of a run
    min_run_footholds: int = 10  # short_run: runs with fewer footholds are flagged whole
    slip_threshold_m: float = contract.HEAVY_SLIP_BOUNDARY_M  # after_slip: a heavy slip
    after_slip_footholds: int = 4  # after_slip: this many footholds after a slip
    # short_touchdown: stances shorter than this. Our choice (the thesis gives none): a crawl
    # stance lasts about a second, while taps and contact chatter while tripping last a few
    # control cycles; 50 ms also keeps at least 5 samples at 100 Hz for the slip estimate.
    min_stance_duration_s: float = 0.05
    min_stance_samples: int = 2  # fewer samples cannot show a slip: a false record
    # Label: touchdown and lift-off are the first and last samples whose contact force is at
    # least this (contract.loaded_bounds; docs/simulator.md).
    loaded_contact_force_n: float = contract.LOADED_CONTACT_FORCE_N
    patch_centre: str = PATCH_CENTRE_FOOT  # one of PATCH_CENTRES
    # Output layout.
    chunk_rows: int = 4096  # rows per HDF5 chunk (and per write)
    compression: str = 'gzip'  # readable by every HDF5 library (lzf is h5py-only)
    compression_level: int = 1  # gzip 1 + shuffle: about the size of level 4, 30 % faster
    terrain_cache_size: int = 8  # terrains kept decoded (thesis 4.1: 8 terrains)

    def __post_init__(self) -> None:
        problems = []
        if not 0 < self.patch_size_px <= self.extract_size_px:
            problems.append('need 0 < patch_size_px <= extract_size_px')
        if self.patch_size_px * 2**0.5 > self.extract_size_px + 1e-9:
            problems.append(
                'patch_size_px * sqrt(2) > extract_size_px: rotated corners would '
                'fall outside the extracted patch'
            )
        for name in ('patch_pitch_m', 'heightmap_scale_m', 'slip_threshold_m'):
            if not getattr(self, name) > 0:
                problems.append(f'{name} must be > 0')
        for name in (
            'edge_footholds',
            'min_run_footholds',
            'after_slip_footholds',
            'min_stance_samples',
        ):
            if getattr(self, name) < 0:
                problems.append(f'{name} must be >= 0')
        if self.min_stance_duration_s < 0:
            problems.append('min_stance_duration_s must be >= 0')
        if self.loaded_contact_force_n < 0:
            problems.append('loaded_contact_force_n must be >= 0')
        if self.chunk_rows < 1 or self.terrain_cache_size < 1:
            problems.append('chunk_rows and terrain_cache_size must be >= 1')
        if self.patch_centre not in PATCH_CENTRES:
            problems.append(f'patch_centre must be one of {PATCH_CENTRES}')
        if self.compression not in ('gzip', 'lzf', 'none'):
            problems.append("compression must be 'gzip', 'lzf' or 'none'")
        if problems:
            raise ValueError('invalid DatasetConfig: ' + '; '.join(problems))

    @property
    def centre_px(self) -> int:
        """Index of the touchdown pixel in the cropped patch ([10, 10] for 20 x 20)."""
        return self.patch_size_px // 2

    def to_json(self) -> str:
        """Canonical JSON (sorted keys) saved in the dataset and compared on --append."""
        return json.dumps(dataclasses.asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> DatasetConfig:
        """The config saved by to_json; unknown keys are an error."""
        return cls(**json.loads(text))
