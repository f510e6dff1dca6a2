"""Recordings -> HDF5 foothold dataset (thesis 2.2 and 3.1.6); schema in docs/dataset_schema.md.

`build_dataset` reads recordings one at a time, labels each foothold (slip, filters),
extracts its yaw-aligned heightmap patch and writes chunked, compressed columns.
"""

from foothold_learning.dataset.build_config import (
    BUILDER_VERSION,
    FILTER_NAMES,
    FOOT_CODES,
    FOOT_NAMES,
    DatasetConfig,
)
from foothold_learning.dataset.builder import BuildReport, build_dataset

__all__ = [
    'BUILDER_VERSION',
    'FILTER_NAMES',
    'FOOT_CODES',
    'FOOT_NAMES',
    'BuildReport',
    'DatasetConfig',
    'build_dataset',
]
