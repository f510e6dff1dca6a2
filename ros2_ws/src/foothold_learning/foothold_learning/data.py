"""Load the foothold HDF5 dataset (docs/architecture.md contract) and select rows by filter."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from foothold_learning import contract
from foothold_learning.errors import DatasetError

GROUP = 'footholds'
# The patch-and-label contract's constants, under the names learning code imports from here.
PATCH_SIZE_PX = contract.PATCH_SIZE_PX
CENTER_PX = contract.CENTRE_PX
DEFAULT_HEIGHTMAP_SCALE_M = contract.HEIGHTMAP_SCALE_M
DEFAULT_PIXEL_PITCH_M = contract.PIXEL_PITCH_M
FILTER_NAMES = contract.FILTER_NAMES
# Fields learning reads, with their per-row shape (None: any trailing shape).
REQUIRED_FIELDS = {
    'heightmap': (PATCH_SIZE_PX, PATCH_SIZE_PX),
    'heightmap_raw_m': (PATCH_SIZE_PX, PATCH_SIZE_PX),
    'slip_m': (),
    'filter_flags': (),
    'run_id': (),
    'terrain_id': (),
}
OPTIONAL_FIELDS = ('foot_id', 'body_yaw_rad', 'touchdown_position_m')
VERSION_ATTRS = ('builder_version', 'schema_version', 'version')
HASH_CHUNK_BYTES = 1 << 20


@dataclass(frozen=True)
class FootholdDataset:
    """All rows of one dataset file, as numpy arrays (one row per foothold)."""

    path: str
    sha256: str
    heightmap: np.ndarray  # (N, 20, 20) float32, normalised (contract)
    heightmap_raw_m: np.ndarray  # (N, 20, 20) float32, metres
    slip_m: np.ndarray  # (N,) float32, metres (thesis 2.1: contact to lift-off distance)
    filter_flags: np.ndarray  # (N,) uint8, bit i = filter_names[i]
    filter_names: tuple[str, ...]
    run_id: np.ndarray  # (N,) str
    terrain_id: np.ndarray  # (N,) str
    foot_id: np.ndarray | None  # (N,) uint8, 0 LF, 1 RF, 2 LH, 3 RH
    body_yaw_rad: np.ndarray | None
    touchdown_position_m: np.ndarray | None
    heightmap_scale_m: float
    builder_version: str
    pixel_pitch_m: float = DEFAULT_PIXEL_PITCH_M

    def __len__(self) -> int:
        """Number of footholds (rows)."""
        return int(self.slip_m.shape[0])


def file_sha256(path: str | Path) -> str:
    """Sha256 of the file's bytes, recorded in every model's metadata."""
    digest = hashlib.sha256()
    with open(path, 'rb') as stream:
        for block in iter(lambda: stream.read(HASH_CHUNK_BYTES), b''):
            digest.update(block)
    return digest.hexdigest()


def _builder_version(handle: h5py.File) -> str:
    """The builder version recorded in the file, if the builder wrote one."""
    for owner in (handle, handle.get(GROUP)):
        if owner is None:
            continue
        for name in VERSION_ATTRS:
            if name in owner.attrs:
                value = owner.attrs[name]
                return value.decode() if isinstance(value, bytes) else str(value)
    return 'unknown (no builder_version attribute)'


def _strings(dataset: h5py.Dataset) -> np.ndarray:
    """Read a vlen UTF-8 (or fixed bytes) string column as a numpy str array."""
    values = dataset.asstr()[()] if dataset.dtype.kind in 'OS' else dataset[()]
    return np.asarray(values, dtype=str)


def _read_field(group: h5py.Group, name: str, n_rows: int, where: str, version: str):
    """Read one column and check its row count and per-row shape against the contract."""
    if name not in group:
        raise DatasetError(
            f'{where}: field /{GROUP}/{name} is missing (dataset builder version: {version}); '
            f'learning needs {sorted(REQUIRED_FIELDS)}. Rebuild the dataset with a builder '
            'that follows docs/architecture.md.')
    column = group[name]
    values = _strings(column) if name in ('run_id', 'terrain_id') else column[()]
    expected = REQUIRED_FIELDS.get(name)
    if values.shape[0] != n_rows or (expected is not None and values.shape[1:] != expected):
        raise DatasetError(
            f'{where}: /{GROUP}/{name} has shape {values.shape}, expected '
            f'({n_rows}, {", ".join(map(str, expected or ()))}) (builder version: {version})')
    return values


def load_dataset(path: str | Path) -> FootholdDataset:
    """Read a dataset file whole; raise DatasetError naming any missing or malformed field."""
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f'dataset {path} does not exist; build it with `foothold dataset`')
    try:
        handle = h5py.File(path, 'r')
    except OSError as err:
        raise DatasetError(f'dataset {path} is not a readable HDF5 file: {err}') from err
    with handle:
        version = _builder_version(handle)
        if GROUP not in handle:
            raise DatasetError(
                f'{path}: group /{GROUP} is missing (builder version: {version})')
        group = handle[GROUP]
        if 'slip_m' not in group:
            _read_field(group, 'slip_m', 0, str(path), version)
        n_rows = int(group['slip_m'].shape[0])
        fields = {name: _read_field(group, name, n_rows, str(path), version)
                  for name in REQUIRED_FIELDS}
        optional = {name: (group[name][()] if name in group else None)
                    for name in OPTIONAL_FIELDS}
        names = group['filter_flags'].attrs.get('filter_names', FILTER_NAMES)
        filter_names = tuple(n.decode() if isinstance(n, bytes) else str(n) for n in names)
        attrs = group['heightmap'].attrs
        scale = float(attrs.get('heightmap_scale_m', DEFAULT_HEIGHTMAP_SCALE_M))
        pitch = float(attrs.get('pixel_pitch_m', DEFAULT_PIXEL_PITCH_M))
    return FootholdDataset(
        path=str(path), sha256=file_sha256(path),
        heightmap=np.asarray(fields['heightmap'], dtype=np.float32),
        heightmap_raw_m=np.asarray(fields['heightmap_raw_m'], dtype=np.float32),
        slip_m=np.asarray(fields['slip_m'], dtype=np.float32),
        filter_flags=np.asarray(fields['filter_flags'], dtype=np.uint8),
        filter_names=filter_names, run_id=fields['run_id'], terrain_id=fields['terrain_id'],
        foot_id=optional['foot_id'], body_yaw_rad=optional['body_yaw_rad'],
        touchdown_position_m=optional['touchdown_position_m'],
        heightmap_scale_m=scale, builder_version=version, pixel_pitch_m=pitch)


def filter_mask(dataset: FootholdDataset, names: Sequence[str] | None = None) -> np.ndarray:
    """Rows that no chosen filter flags (thesis 3.1.6: filters are chosen at learning time)."""
    chosen = dataset.filter_names if names is None else tuple(names)
    unknown = sorted(set(chosen) - set(dataset.filter_names))
    if unknown:
        raise DatasetError(
            f'unknown filter(s) {unknown}; the dataset defines {list(dataset.filter_names)}')
    bits = 0
    for name in chosen:
        bits |= 1 << dataset.filter_names.index(name)
    return (dataset.filter_flags & np.uint8(bits)) == 0


def filter_counts(dataset: FootholdDataset) -> dict[str, int]:
    """How many rows each filter flags (a row may be flagged by several)."""
    return {name: int(np.count_nonzero(dataset.filter_flags & np.uint8(1 << i)))
            for i, name in enumerate(dataset.filter_names)}
