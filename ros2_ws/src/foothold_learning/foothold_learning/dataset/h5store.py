"""The HDF5 layout of the dataset (docs/dataset_schema.md): create, append in chunks, read."""

from __future__ import annotations

import json
from dataclasses import dataclass

import h5py
import numpy as np

from foothold_learning.dataset.build_config import (
    BUILDER_VERSION,
    FILTER_NAMES,
    FOOT_NAMES,
    FORMAT_NAME,
    SCHEMA_VERSION,
    DatasetConfig,
)
from foothold_learning.errors import DatasetError

STRING = h5py.string_dtype('utf-8')
FOOTHOLDS = 'footholds'
PATHS = 'foot_paths'
INPUTS = 'inputs'
REPORTS = 'build_reports'
PATH_CHUNK_FACTOR = 16  # path samples per foothold row in a chunk (stances of ~16+ samples)
INPUT_CHUNK_ROWS = 256
FILTER_PARAMETERS = (
    'edge_footholds',
    'min_run_footholds',
    'slip_threshold_m',
    'after_slip_footholds',
    'min_stance_duration_s',
    'min_stance_samples',
)
# HDF5 chunk cache per open dataset (each has its own). The 6.6 MB heightmap chunks do not
# fit: ChunkAlignedColumns writes every chunk whole, so none is read back.
CHUNK_CACHE_BYTES = 4 << 20


@dataclass(frozen=True)
class Field:
    """One column: dtype, shape of one row, unit and meaning (copied into attributes)."""

    dtype: object
    row_shape: tuple[int, ...]
    units: str
    description: str


def foothold_fields(config: DatasetConfig) -> dict[str, Field]:
    """The columns of /footholds, one row per foothold."""
    s = (config.patch_size_px, config.patch_size_px)
    f4, f8, i4, i8, u1 = np.float32, np.float64, np.int32, np.int64, np.uint8
    return {
        'heightmap': Field(f4, s, '1', 'normalised patch 0.5 * (h - h[c, c]) / scale + 0.5'),
        'heightmap_raw_m': Field(f4, s, 'm', 'terrain height patch, same pixels as heightmap'),
        'slip_m': Field(f4, (), 'm', '3D distance touchdown to lift-off contact point'),
        'foot_slip_m': Field(
            f4,
            (),
            'm',
            '3D distance touchdown to lift-off ball centre, same '
            'loaded samples; NaN without a recorded ball centre',
        ),
        'has_foot_centre': Field(u1, (), '1', '1: the recording has the ball centre (format 2)'),
        'max_displacement_m': Field(f4, (), 'm', 'largest 3D distance from touchdown in stance'),
        'slip_direction_body_rad': Field(
            f4,
            (),
            'rad',
            'direction of touchdown->lift-off in body xy at touchdown yaw, 0 forward, +pi/2 left',
        ),
        'filter_flags': Field(u1, (), '1', 'bit i set: filter filter_names[i] fired'),
        'run_id': Field(STRING, (), '', '<meta.run_id>@<meta.date> of the recording'),
        'terrain_id': Field(STRING, (), '', 'terrain the run walked on'),
        'foot_id': Field(u1, (), '1', '0 LF, 1 RF, 2 LH, 3 RH (attr foot_names)'),
        'foothold_index': Field(i4, (), '1', 'foothold index in its recording'),
        'input_index': Field(i4, (), '1', 'row of /inputs this foothold came from'),
        'body_quaternion': Field(f4, (4,), '1', 'body orientation at touchdown, x y z w, world'),
        'body_yaw_rad': Field(f4, (), 'rad', 'body yaw at touchdown, world frame'),
        'touchdown_position_m': Field(f4, (3,), 'm', 'contact point at touchdown, world'),
        'liftoff_position_m': Field(f4, (3,), 'm', 'last contact point before lift-off, world'),
        'foot_touchdown_position_m': Field(f4, (3,), 'm', 'ball centre at touchdown, world'),
        'foot_liftoff_position_m': Field(f4, (3,), 'm', 'ball centre at lift-off, world'),
        'other_feet_position_m': Field(
            f4,
            (3, 3),
            'm',
            'last known ball centre (contact point without one) of each other foot at '
            'touchdown, foot-id order without the foot itself, world; NaN: not known yet',
        ),
        'patch_centre_m': Field(
            f8,
            (3,),
            'm',
            'world point the patch is centred on (its xy; contract.patches_for_points input)',
        ),
        'patch_heading_rad': Field(
            f8,
            (),
            'rad',
            'heading of the patch (body yaw at touchdown), float64 as the builder used it',
        ),
        'touchdown_time_s': Field(f8, (), 's', 'sim time of touchdown'),
        'stance_duration_s': Field(f4, (), 's', 'last minus first stance sample time'),
        'path_start': Field(i8, (), '1', 'first row of this foothold in /foot_paths'),
        'path_length': Field(i4, (), '1', 'number of /foot_paths rows (stance samples)'),
    }


PATH_FIELDS = {
    'position_m': Field(np.float32, (3,), 'm', 'contact point during stance, world frame'),
    'foot_centre_m': Field(np.float32, (3,), 'm', 'ball centre during stance (NaN: absent)'),
    'time_s': Field(np.float32, (), 's', 'time since touchdown'),
}
INPUT_FIELDS = {
    'path': Field(STRING, (), '', 'absolute path of the recording when it was added'),
    'sha256': Field(STRING, (), '', 'sha256 of the file bytes (identity for --append)'),
    'recording_key': Field(STRING, (), '', 'top-level key (recording date) of the file'),
    'run_id': Field(STRING, (), '', 'run_id given to its footholds'),
    'terrain_id': Field(STRING, (), '', 'terrain of the run'),
    'n_footholds': Field(np.int32, (), '1', 'footholds taken from the file'),
    'first_row': Field(np.int64, (), '1', 'first /footholds row of the file'),
}


def _create_columns(
    group: h5py.Group, fields: dict[str, Field], chunk_rows: int, config: DatasetConfig
) -> None:
    """Empty, resizable, chunked and compressed datasets for each field."""
    for name, spec in fields.items():
        options = {}
        if config.compression != 'none':
            options['compression'] = config.compression
            if config.compression == 'gzip':
                options['compression_opts'] = config.compression_level
            options['shuffle'] = spec.dtype is not STRING
        dataset = group.create_dataset(
            name,
            shape=(0, *spec.row_shape),
            maxshape=(None, *spec.row_shape),
            chunks=(chunk_rows, *spec.row_shape),
            dtype=spec.dtype,
            track_times=False,
            **options,
        )
        dataset.attrs['units'] = spec.units
        dataset.attrs['description'] = spec.description


def create_layout(h5: h5py.File, config: DatasetConfig, terrains_dir: str) -> None:
    """Create every group, column and attribute of an empty dataset."""
    h5.attrs['format'] = FORMAT_NAME
    h5.attrs['schema_version'] = SCHEMA_VERSION
    h5.attrs['builder_version'] = BUILDER_VERSION
    h5.attrs['builder'] = 'foothold_learning.dataset'
    h5.attrs['config_json'] = config.to_json()
    h5.attrs['terrains_dir'] = terrains_dir
    footholds = h5.create_group(FOOTHOLDS, track_order=True)
    _create_columns(footholds, foothold_fields(config), config.chunk_rows, config)
    footholds.attrs['filter_names'] = list(FILTER_NAMES)
    footholds.attrs['foot_names'] = list(FOOT_NAMES)
    flags = footholds['filter_flags']
    flags.attrs['filter_names'] = list(FILTER_NAMES)
    for name in FILTER_PARAMETERS:  # the thresholds, also in config_json
        flags.attrs[name] = getattr(config, name)
    footholds['foot_id'].attrs['foot_names'] = list(FOOT_NAMES)
    heightmap = footholds['heightmap']
    heightmap.attrs['heightmap_scale_m'] = config.heightmap_scale_m
    heightmap.attrs['formula'] = 'X = 0.5 * (h - h[c, c]) / heightmap_scale_m + 0.5'
    for name in ('heightmap', 'heightmap_raw_m'):
        footholds[name].attrs['centre_px'] = config.centre_px
        footholds[name].attrs['pixel_pitch_m'] = config.patch_pitch_m
        footholds[name].attrs['orientation'] = (
            'patch[row, col]: +col = forward (body x at touchdown yaw), +row = left (body y); '
            'patch[c, c] = touchdown point; imshow(origin="lower") shows it from above'
        )
        footholds[name].attrs['patch_centre'] = config.patch_centre
    _create_columns(
        h5.create_group(PATHS, track_order=True),
        PATH_FIELDS,
        config.chunk_rows * PATH_CHUNK_FACTOR,
        config,
    )
    _create_columns(
        h5.create_group(INPUTS, track_order=True), INPUT_FIELDS, INPUT_CHUNK_ROWS, config
    )
    h5.create_dataset(
        REPORTS, shape=(0,), maxshape=(None,), dtype=STRING, chunks=(16,), track_times=False
    )


def stored_config(h5: h5py.File, shown_as: object = None) -> DatasetConfig:
    """The config a dataset was built with; DatasetError if the file is not a dataset.
    `shown_as` names the file in messages (the user's path, not the temporary copy)."""
    name = shown_as or h5.filename
    if h5.attrs.get('format') != FORMAT_NAME or FOOTHOLDS not in h5:
        raise DatasetError(
            f'{name} is not a foothold dataset (format attribute '
            f'{h5.attrs.get("format")!r}); build a new one without --append'
        )
    if int(h5.attrs.get('schema_version', -1)) != SCHEMA_VERSION:
        raise DatasetError(
            f'{name} has schema version {h5.attrs.get("schema_version")}, '
            f'this builder writes {SCHEMA_VERSION}; rebuild it from the recordings'
        )
    return DatasetConfig.from_json(h5.attrs['config_json'])


class ChunkAlignedColumns:
    """Buffers rows for the columns of one group and writes them whole chunks at a time.

    Each write ends on a chunk boundary, so every chunk is compressed and written once. A
    write ending mid-chunk would leave a partial chunk that the next write must read back,
    decompress, recompress and store again in new file space: the heightmap chunks
    (chunk_rows x 20 x 20 float32, 6.6 MB) do not fit the chunk cache, and that rewrite
    made the build slower per foothold the larger the campaign. Rows are copied
    once, into one preallocated chunk per column.
    """

    def __init__(self, group: h5py.Group, names: list[str]) -> None:
        self._group = group
        first = group[names[0]]
        self.chunk_rows = first.chunks[0]  # create_layout gives a group's columns one chunking
        self.rows_written = first.shape[0]
        self._buffers = {
            name: np.empty((self.chunk_rows, *group[name].shape[1:]), dtype=group[name].dtype)
            for name in names
        }
        self._filled = 0
        # An appended file may end mid-chunk: the first write fills that chunk up.
        self._room = self.chunk_rows - self.rows_written % self.chunk_rows

    def add(self, values: dict[str, np.ndarray], n_rows: int) -> None:
        """Queue n_rows rows (one array per column); write each chunk as it fills."""
        done = 0
        while done < n_rows:
            take = min(n_rows - done, self._room - self._filled)
            for name, buffer in self._buffers.items():
                buffer[self._filled : self._filled + take] = values[name][done : done + take]
            self._filled += take
            done += take
            if self._filled == self._room:
                self.flush()

    def flush(self) -> None:
        """Write every buffered row (the last chunk may be partial)."""
        if not self._filled:
            return
        start, end = self.rows_written, self.rows_written + self._filled
        for name, buffer in self._buffers.items():
            dataset = self._group[name]
            dataset.resize(end, axis=0)
            dataset[start:end] = buffer[: self._filled]
        self.rows_written = end
        self._room = self.chunk_rows - end % self.chunk_rows
        self._filled = 0


class DatasetAppender:
    """Queues whole runs and writes them to an open dataset, chunk by chunk per group."""

    def __init__(self, h5: h5py.File, config: DatasetConfig) -> None:
        self._h5 = h5
        self._fields = foothold_fields(config)
        self._rows = ChunkAlignedColumns(h5[FOOTHOLDS], list(self._fields))
        self._paths = ChunkAlignedColumns(h5[PATHS], list(PATH_FIELDS))
        self._inputs = ChunkAlignedColumns(h5[INPUTS], list(INPUT_FIELDS))
        self.n_rows = self._rows.rows_written
        self.n_path = self._paths.rows_written
        self.n_inputs = self._inputs.rows_written

    def known_checksums(self) -> set[str]:
        """Sha256 of every input already in the file."""
        return set(self._h5[INPUTS]['sha256'].asstr()[()])

    def add_run(
        self,
        columns: dict[str, np.ndarray],
        paths: dict[str, np.ndarray],
        source: dict[str, object],
    ) -> None:
        """Queue one run's rows (path_start relative to the run) and its /inputs row."""
        n = columns['slip_m'].shape[0]
        rows = {}
        for name, spec in self._fields.items():
            if name == 'input_index':
                value = np.full(n, self.n_inputs, dtype=np.int32)
            elif name == 'path_start':
                value = columns[name] + self.n_path
            else:
                value = columns[name]
            rows[name] = np.asarray(value, dtype=object if spec.dtype is STRING else spec.dtype)
        n_path = paths['time_s'].shape[0]
        source = {**source, 'n_footholds': n, 'first_row': self.n_rows}
        inputs = {
            name: np.array([source[name]], dtype=object if spec.dtype is STRING else spec.dtype)
            for name, spec in INPUT_FIELDS.items()
        }
        self._rows.add(rows, n)
        self._paths.add(paths, n_path)  # float32 by the copy into the chunk buffer
        self._inputs.add(inputs, 1)
        self.n_rows += n
        self.n_path += n_path
        self.n_inputs += 1

    def flush(self) -> None:
        """Write everything buffered."""
        for columns in (self._rows, self._paths, self._inputs):
            columns.flush()

    def add_report(self, report: dict) -> None:
        """Store one build report (JSON) in /build_reports and as the root attribute."""
        text = json.dumps(report, sort_keys=True)
        reports = self._h5[REPORTS]
        reports.resize(reports.shape[0] + 1, axis=0)
        reports[-1] = text
        self._h5.attrs['last_report_json'] = text


def read_columns(
    h5: h5py.File, names: list[str] | None = None, group: str = FOOTHOLDS
) -> dict[str, np.ndarray]:
    """Read whole columns of a group (strings as str arrays)."""
    out = {}
    for name in names if names is not None else list(h5[group]):
        dataset = h5[group][name]
        out[name] = (
            np.asarray(dataset.asstr()[()], dtype=str)
            if dataset.dtype.kind == 'O'
            else dataset[()]
        )
    return out
