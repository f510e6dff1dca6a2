"""Load the foothold HDF5 dataset (docs/architecture.md contract) and select rows by filter."""

from __future__ import annotations

import dataclasses
import hashlib
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from foothold_learning import contract
from foothold_learning.dataset.build_config import SCHEMA_VERSION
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
OPTIONAL_FIELDS = ('foot_id', 'body_yaw_rad', 'touchdown_position_m', 'slip_direction_body_rad')
# Training labels (--target): the ball-centre slip (default; what a planner places) or the
# contact-point slip of the thesis (docs/dataset_schema.md).
TARGET_FOOT = 'foot'
TARGET_CONTACT = 'contact'
TARGETS = (TARGET_FOOT, TARGET_CONTACT)
TARGET_COLUMNS = {TARGET_FOOT: 'foot_slip_m, ball centre', TARGET_CONTACT: 'slip_m, contact point'}
FOOT_LABEL_FIELDS = ('foot_slip_m', 'has_foot_centre')
VERSION_ATTRS = ('builder_version', 'schema_version', 'version')
# What the robot-state inputs (state_inputs.state_features) are computed from at load time.
STATE_SOURCE_FIELDS = (
    'foot_id',
    'body_quaternion',
    'foot_touchdown_position_m',
    'touchdown_position_m',
    'other_feet_position_m',
)
HASH_CHUNK_BYTES = 1 << 20


@dataclass(frozen=True)
class FootholdDataset:
    """All rows of one dataset file, as numpy arrays (one row per foothold)."""

    path: str
    sha256: str
    heightmap: np.ndarray  # (N, 20, 20) float32, normalised (contract)
    heightmap_raw_m: np.ndarray  # (N, 20, 20) float32, metres
    slip_m: np.ndarray  # (N,) float32, metres: the training label of `target`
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
    target: str = TARGET_CONTACT  # which label slip_m is (TARGETS)
    contact_slip_m: np.ndarray | None = None  # (N,) contact-point label (slip_m in the file)
    foot_slip_m: np.ndarray | None = None  # (N,) ball-centre label; None: file has none
    patch_centre: str = TARGET_CONTACT  # where the patches are centred ('foot' | 'contact')
    rows_dropped: int = 0  # rows of the file left out for this target (no ball centre)
    # (N, STATE_FEATURES) float32 robot state at touchdown (state_inputs; NaN where a foot was
    # not known yet); None: the file has no other_feet_position_m (schema version 2)
    state: np.ndarray | None = None
    schema_version: int | None = None  # the file's, None when it records none
    slip_direction_body_rad: np.ndarray | None = None  # (N,) rad, 0 forward, +pi/2 left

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
            'that follows docs/architecture.md.'
        )
    column = group[name]
    values = _strings(column) if name in ('run_id', 'terrain_id') else column[()]
    expected = REQUIRED_FIELDS.get(name)
    if values.shape[0] != n_rows or (expected is not None and values.shape[1:] != expected):
        raise DatasetError(
            f'{where}: /{GROUP}/{name} has shape {values.shape}, expected '
            f'({n_rows}, {", ".join(map(str, expected or ()))}) (builder version: {version})'
        )
    return values


def load_dataset(path: str | Path, target: str | None = None) -> FootholdDataset:
    """Read a dataset file whole; raise DatasetError naming any missing or malformed field.

    `target` picks the label in `slip_m`: 'foot' (ball centre), 'contact' (contact point), or
    None: 'foot' when the file has ball-centre labels, else 'contact' (files built before
    builder 1.2). Rows without a ball centre (recordings of format 1) are dropped with a
    warning for target 'foot', and for any target when the patches are centred on the ball
    (their patches sit on the contact point).
    """
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f'dataset {path} does not exist; build it with `foothold dataset`')
    try:
        handle = h5py.File(path, 'r')
    except OSError as err:
        raise DatasetError(f'dataset {path} is not a readable HDF5 file: {err}') from err
    with handle:
        version = _builder_version(handle)
        schema = handle.attrs.get('schema_version')
        if schema is not None and int(schema) > SCHEMA_VERSION:
            raise DatasetError(
                f'dataset {path} has schema version {schema}, newer than this reader '
                f'({SCHEMA_VERSION}); update Foothold, or rebuild it from the recordings'
            )
        if GROUP not in handle:
            raise DatasetError(f'{path}: group /{GROUP} is missing (builder version: {version})')
        group = handle[GROUP]
        if 'slip_m' not in group:
            _read_field(group, 'slip_m', 0, str(path), version)
        n_rows = int(group['slip_m'].shape[0])
        fields = {
            name: _read_field(group, name, n_rows, str(path), version) for name in REQUIRED_FIELDS
        }
        optional = {name: (group[name][()] if name in group else None) for name in OPTIONAL_FIELDS}
        state = _state_vectors(group, n_rows, str(path), version)
        foot = {
            name: _read_field(group, name, n_rows, str(path), version)
            for name in FOOT_LABEL_FIELDS
            if name in group
        }
        centre = attrs_text(group['heightmap'].attrs.get('patch_centre', TARGET_CONTACT))
        names = group['filter_flags'].attrs.get('filter_names', FILTER_NAMES)
        filter_names = tuple(n.decode() if isinstance(n, bytes) else str(n) for n in names)
        attrs = group['heightmap'].attrs
        scale = float(attrs.get('heightmap_scale_m', DEFAULT_HEIGHTMAP_SCALE_M))
        pitch = float(attrs.get('pixel_pitch_m', DEFAULT_PIXEL_PITCH_M))
    dataset = FootholdDataset(
        path=str(path),
        sha256=file_sha256(path),
        heightmap=np.asarray(fields['heightmap'], dtype=np.float32),
        heightmap_raw_m=np.asarray(fields['heightmap_raw_m'], dtype=np.float32),
        slip_m=np.asarray(fields['slip_m'], dtype=np.float32),
        filter_flags=np.asarray(fields['filter_flags'], dtype=np.uint8),
        filter_names=filter_names,
        run_id=fields['run_id'],
        terrain_id=fields['terrain_id'],
        foot_id=optional['foot_id'],
        body_yaw_rad=optional['body_yaw_rad'],
        touchdown_position_m=optional['touchdown_position_m'],
        heightmap_scale_m=scale,
        builder_version=version,
        pixel_pitch_m=pitch,
        contact_slip_m=np.asarray(fields['slip_m'], dtype=np.float32),
        foot_slip_m=(
            np.asarray(foot['foot_slip_m'], dtype=np.float32)
            if len(foot) == len(FOOT_LABEL_FIELDS)
            else None
        ),
        patch_centre=centre,
        state=state,
        schema_version=None if schema is None else int(schema),
        slip_direction_body_rad=optional['slip_direction_body_rad'],
    )
    return select_target(dataset, target, foot.get('has_foot_centre'))


def _state_vectors(group: h5py.Group, n_rows: int, where: str, version: str):
    """The robot-state vectors of every row, or None when the file lacks their sources.

    The candidate is the ball centre at touchdown, the contact point where there is none.
    """
    if any(name not in group for name in STATE_SOURCE_FIELDS):
        return None
    from foothold_learning.state_inputs import state_features

    shapes = {'body_quaternion': (4,), 'other_feet_position_m': (3, 3)}
    values = {}
    for name in STATE_SOURCE_FIELDS:
        column = group[name][()]
        expected = shapes.get(name, (3,) if name.endswith('_m') else ())
        if column.shape != (n_rows, *expected):
            raise DatasetError(
                f'{where}: /{GROUP}/{name} has shape {column.shape}, expected '
                f'{(n_rows, *expected)} (builder version: {version}); rebuild the dataset'
            )
        values[name] = column
    candidate = np.where(
        np.isfinite(values['foot_touchdown_position_m']),
        values['foot_touchdown_position_m'],
        values['touchdown_position_m'],
    )
    return state_features(
        values['foot_id'], values['body_quaternion'], candidate, values['other_feet_position_m']
    )


def attrs_text(value: object) -> str:
    """An HDF5 string attribute as str."""
    return value.decode() if isinstance(value, bytes) else str(value)


def select_target(
    dataset: FootholdDataset, target: str | None, has_foot_centre: np.ndarray | None
) -> FootholdDataset:
    """The dataset with slip_m = the chosen label and only the rows usable for it."""
    if target is not None and target not in TARGETS:
        raise DatasetError(f'unknown target {target!r}; choose one of {TARGETS}')
    if dataset.foot_slip_m is None or has_foot_centre is None:
        if target == TARGET_FOOT:
            raise DatasetError(
                f'{dataset.path} has no ball-centre label foot_slip_m (builder version '
                f'{dataset.builder_version}); rebuild it from recordings of format 2 or use '
                '--target contact'
            )
        return dataclasses.replace(dataset, target=TARGET_CONTACT)
    target = target or TARGET_FOOT
    has = np.asarray(has_foot_centre, dtype=bool)
    keep = has if (target == TARGET_FOOT or dataset.patch_centre == TARGET_FOOT) else None
    if keep is not None and not keep.all():
        warnings.warn(
            f'{dataset.path}: dropped {int((~keep).sum())} of {keep.size} footholds whose '
            f'recording has no ball centre (format 1) for target {target!r} with patches on '
            f'the {dataset.patch_centre} centre',
            stacklevel=3,
        )
    label = dataset.foot_slip_m if target == TARGET_FOOT else dataset.contact_slip_m
    dataset = dataclasses.replace(dataset, target=target, slip_m=label)
    return dataset if keep is None or keep.all() else subset_rows(dataset, keep)


def subset_rows(dataset: FootholdDataset, keep: np.ndarray) -> FootholdDataset:
    """The dataset restricted to the rows where `keep` is true."""
    rows = {
        field.name: getattr(dataset, field.name)[keep]
        for field in dataclasses.fields(dataset)
        if isinstance(getattr(dataset, field.name), np.ndarray)
    }
    return dataclasses.replace(dataset, **rows, rows_dropped=int((~keep).sum()))


def filter_mask(dataset: FootholdDataset, names: Sequence[str] | None = None) -> np.ndarray:
    """Rows that no chosen filter flags (thesis 3.1.6: filters are chosen at learning time)."""
    chosen = dataset.filter_names if names is None else tuple(names)
    unknown = sorted(set(chosen) - set(dataset.filter_names))
    if unknown:
        raise DatasetError(
            f'unknown filter(s) {unknown}; the dataset defines {list(dataset.filter_names)}'
        )
    bits = 0
    for name in chosen:
        bits |= 1 << dataset.filter_names.index(name)
    return (dataset.filter_flags & np.uint8(bits)) == 0


def filter_counts(dataset: FootholdDataset) -> dict[str, int]:
    """How many rows each filter flags (a row may be flagged by several)."""
    return {
        name: int(np.count_nonzero(dataset.filter_flags & np.uint8(1 << i)))
        for i, name in enumerate(dataset.filter_names)
    }
