"""Building the HDF5 file: schema, determinism, append, bad inputs, no overwrite, chunk writes."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from foothold_learning.dataset import BUILDER_VERSION, FILTER_NAMES, DatasetConfig, build_dataset
from foothold_learning.dataset.compare import dataset_differences
from foothold_learning.dataset.features import run_rows
from foothold_learning.dataset.h5store import (
    STRING,
    ChunkAlignedColumns,
    foothold_fields,
    read_columns,
)
from foothold_learning.dataset.inputs import file_sha256
from foothold_learning.dataset.terrain_cache import TerrainCache, default_terrain_loader
from foothold_learning.errors import DatasetError, OutputExistsError
from foothold_recorder.recording import default_filename, read_recording, write_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.synthetic_recordings import synthetic_recording

N_RUNS = 5
FOOTHOLDS_PER_RUN = 40


@pytest.fixture(scope='module')
def campaign(tmp_path_factory) -> tuple[Path, Path, list[Path]]:
    """Two terrains and five recordings (runs 0-2 on t_a, 3-4 on t_b), names in time order."""
    root = tmp_path_factory.mktemp('campaign')
    terrains = {
        tid: generate_terrain(TerrainConfig(size_px=301), seed=s, terrain_id=tid)
        for s, tid in enumerate(('t_a', 't_b'))
    }
    for terrain in terrains.values():
        save_terrain(terrain, root / 'terrains')
    rng = np.random.default_rng(42)
    files = []
    for r in range(N_RUNS):
        tid = 't_a' if r < 3 else 't_b'
        recording = synthetic_recording(
            tid,
            f'run-{r}',
            f'2024-05-01T12:00:0{r}.000+00:00',
            FOOTHOLDS_PER_RUN,
            rng,
            start_xy=(-0.6, -0.5 + 0.25 * r),
            yaw_rad=0.3 * r,
            terrain=terrains[tid],
        )
        sub = root / 'rec' / ('a' if r < 3 else 'b')
        sub.mkdir(parents=True, exist_ok=True)
        files.append(write_recording(sub / default_filename(recording.meta), recording))
    return root / 'terrains', root / 'rec', files


def _all_data(path: Path) -> dict[str, np.ndarray]:
    """Every dataset of the file except the build reports (they hold timings)."""
    out = {}
    with h5py.File(path, 'r') as h5:

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and name != 'build_reports':
                out[name] = obj.asstr()[()] if obj.dtype.kind == 'O' else obj[()]

        h5.visititems(visit)
    return out


def _assert_same(left: dict, right: dict, skip: tuple[str, ...] = ()) -> None:
    assert sorted(left) == sorted(right)
    for name in left:
        if name not in skip:
            np.testing.assert_array_equal(left[name], right[name], err_msg=name)


@pytest.mark.slow
def test_schema_round_trip(campaign, tmp_path: Path) -> None:
    terrains, rec, files = campaign
    out = tmp_path / 'ds.h5'
    report = build_dataset([rec], terrains, out)
    n = N_RUNS * FOOTHOLDS_PER_RUN
    assert (report.inputs_read, report.footholds_in, report.rows_in_file) == (N_RUNS, n, n)
    config = DatasetConfig()
    with h5py.File(out, 'r') as h5:
        assert h5.attrs['format'] == 'foothold_dataset'
        assert h5.attrs['builder_version'] == BUILDER_VERSION
        assert DatasetConfig.from_json(h5.attrs['config_json']) == config
        group = h5['footholds']
        for name, spec in foothold_fields(config).items():
            assert group[name].shape == (n, *spec.row_shape), name
            assert group[name].compression == 'gzip' and group[name].chunks is not None
            assert group[name].maxshape[0] is None
        assert list(group['filter_flags'].attrs['filter_names']) == list(FILTER_NAMES)
        assert group['filter_flags'].attrs['slip_threshold_m'] == 0.02
        assert group['filter_flags'].attrs['min_stance_duration_s'] == 0.05
        assert group['heightmap'].attrs['heightmap_scale_m'] == 0.06
        assert group['heightmap'].dtype == np.float32 and group['foot_id'].dtype == np.uint8
        inputs = h5['inputs']
        assert list(inputs['sha256'].asstr()[()]) == [file_sha256(f) for f in files]
        assert list(inputs['n_footholds'][()]) == [FOOTHOLDS_PER_RUN] * N_RUNS
        stored = json.loads(h5['build_reports'].asstr()[0])
        assert stored['footholds_in'] == n and stored['skipped'] == []
        # Row 47 is foothold 7 of run 1: its path and labels give back the recording.
        recording = read_recording(files[1])
        row = 47
        assert group['run_id'].asstr()[row] == 'run-1@2024-05-01T12:00:01.000+00:00'
        assert group['terrain_id'].asstr()[row] == 't_a'
        assert group['foothold_index'][row] == 7 and group['input_index'][row] == 1
        foothold = recording.footholds[7]
        start, length = group['path_start'][row], group['path_length'][row]
        np.testing.assert_array_equal(
            h5['foot_paths/position_m'][start : start + length],
            foothold.foot_position.astype(np.float32),
        )
        np.testing.assert_allclose(
            group['slip_m'][row],
            np.linalg.norm(foothold.foot_position[-1] - foothold.foot_position[0]),
            rtol=1e-6,
        )
        np.testing.assert_allclose(group['body_yaw_rad'][row], 0.3, rtol=1e-6)


def test_learning_loader_reads_the_file(campaign, tmp_path: Path) -> None:
    data = pytest.importorskip('foothold_learning.dataset.reader')
    terrains, rec, _ = campaign
    build_dataset([rec], terrains, tmp_path / 'ds.h5')
    dataset = data.load_dataset(tmp_path / 'ds.h5')
    assert len(dataset) == N_RUNS * FOOTHOLDS_PER_RUN
    assert dataset.filter_names == FILTER_NAMES and dataset.heightmap_scale_m == 0.06


def test_build_is_deterministic_whatever_the_argument_order(campaign, tmp_path: Path) -> None:
    terrains, rec, files = campaign
    build_dataset([rec], terrains, tmp_path / 'one.h5')
    build_dataset(list(reversed(files)), terrains, tmp_path / 'two.h5')
    _assert_same(_all_data(tmp_path / 'one.h5'), _all_data(tmp_path / 'two.h5'))


def test_append_equals_a_full_build(campaign, tmp_path: Path) -> None:
    terrains, rec, _ = campaign
    build_dataset([rec], terrains, tmp_path / 'full.h5')
    build_dataset([rec / 'a'], terrains, tmp_path / 'part.h5')
    report = build_dataset([rec], terrains, tmp_path / 'part.h5', append=True)
    assert (report.inputs_already_present, report.inputs_read) == (3, 2)
    assert report.rows_in_file == N_RUNS * FOOTHOLDS_PER_RUN
    _assert_same(_all_data(tmp_path / 'full.h5'), _all_data(tmp_path / 'part.h5'))
    with h5py.File(tmp_path / 'part.h5', 'r') as h5:
        assert h5['build_reports'].shape == (2,)
    again = build_dataset([rec], terrains, tmp_path / 'part.h5', append=True)
    assert (again.inputs_already_present, again.footholds_in) == (N_RUNS, 0)


def test_append_refuses_another_config(campaign, tmp_path: Path) -> None:
    terrains, rec, _ = campaign
    build_dataset([rec / 'a'], terrains, tmp_path / 'ds.h5')
    before = (tmp_path / 'ds.h5').read_bytes()
    with pytest.raises(DatasetError, match='same config'):
        build_dataset(
            [rec],
            terrains,
            tmp_path / 'ds.h5',
            append=True,
            config=DatasetConfig(slip_threshold_m=0.05),
        )
    assert (tmp_path / 'ds.h5').read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ['ds.h5']


def test_build_refuses_to_overwrite(campaign, tmp_path: Path) -> None:
    terrains, rec, _ = campaign
    out = tmp_path / 'ds.h5'
    out.write_text('precious')
    with pytest.raises(OutputExistsError, match='--append'):
        build_dataset([rec], terrains, out)
    assert out.read_text() == 'precious'
    assert [p.name for p in tmp_path.iterdir()] == ['ds.h5']


def test_bad_inputs_are_skipped_and_reported(campaign, tmp_path: Path) -> None:
    terrains, rec, files = campaign
    inputs = tmp_path / 'inputs'
    shutil.copytree(rec, inputs)
    data = files[0].read_bytes()
    (inputs / 'truncated.json').write_bytes(data[: len(data) // 2])
    (inputs / 'other.json').write_text('{"a": 1, "b": 2}')
    document = json.loads(data)
    ((key, body),) = document.items()
    body['meta']['terrain_id'] = 'missing_terrain'
    body['meta']['run_id'] = 'lost'
    (inputs / 'no_terrain.json').write_text(json.dumps(document))
    (inputs / 'notes.txt').write_text('ignored: not a recording suffix')
    shutil.copy(files[1], inputs / 'copy_of_run1.json')
    (inputs / '.partial.json.abc.tmp').write_bytes(data[:100])
    out = tmp_path / 'ds.h5'
    report = build_dataset([inputs, tmp_path / 'nowhere', inputs / 'notes.txt'], terrains, out)
    reasons = {Path(s['path']).name: s['reason'] for s in report.skipped}
    assert sorted(reasons) == [
        'copy_of_run1.json',
        'no_terrain.json',
        'notes.txt',
        'nowhere',
        'other.json',
        'truncated.json',
    ]
    assert 'truncated or corrupt' in reasons['truncated.json']
    assert 'one top-level key' in reasons['other.json']
    assert (
        'missing_terrain' in reasons['no_terrain.json']
        and '--terrains' in reasons['no_terrain.json']
    )
    assert 'same content' in reasons['copy_of_run1.json']
    assert 'unsupported' in reasons['notes.txt'] and 'no such file' in reasons['nowhere']
    assert report.inputs_read == N_RUNS and report.rows_in_file == N_RUNS * FOOTHOLDS_PER_RUN
    assert 'truncated.json' in report.summary()
    with h5py.File(out, 'r') as h5:
        stored = json.loads(h5.attrs['last_report_json'])
        assert len(stored['skipped']) == 6
        assert 'lost@' not in ' '.join(h5['footholds/run_id'].asstr()[()])


def test_report_counts_filters(campaign, tmp_path: Path) -> None:
    terrains, rec, _ = campaign
    report = build_dataset([rec], terrains, tmp_path / 'ds.h5')
    with h5py.File(tmp_path / 'ds.h5', 'r') as h5:
        flags = h5['footholds/filter_flags'][()]
    assert report.filtered['first_last'] == 8 * N_RUNS
    for i, name in enumerate(FILTER_NAMES):
        assert report.filtered[name] == np.count_nonzero(flags & (1 << i))
    assert report.footholds_kept == np.count_nonzero(flags == 0)
    assert report.footholds_kept + report.footholds_flagged == report.footholds_in


def test_writes_end_on_chunk_boundaries(tmp_path: Path) -> None:
    """Rows reach the file a whole chunk at a time (a partial chunk only at the end)."""
    rng = np.random.default_rng(3)
    with h5py.File(tmp_path / 'columns.h5', 'w') as h5:
        group = h5.create_group('g')
        group.create_dataset('x', (0, 2, 2), maxshape=(None, 2, 2), chunks=(10, 2, 2), dtype='f4')
        group.create_dataset('s', (0,), maxshape=(None,), chunks=(10,), dtype=STRING)
        pieces = [(rng.normal(size=(7, 2, 2)), [f'r{i}'] * 7) for i in range(5)]
        columns = ChunkAlignedColumns(group, ['x', 's'])
        lengths_on_disk = []
        for x, s in pieces[:3]:
            columns.add({'x': x, 's': np.array(s, dtype=object)}, 7)
            lengths_on_disk.append(group['x'].shape[0])
        columns.flush()
        assert lengths_on_disk == [0, 10, 20] and group['x'].shape[0] == 21
        # Appending to a file that ends mid-chunk first fills that chunk up.
        columns = ChunkAlignedColumns(group, ['x', 's'])
        columns.add({'x': pieces[3][0], 's': np.array(pieces[3][1], dtype=object)}, 7)
        assert group['x'].shape[0] == 21
        columns.add({'x': pieces[4][0], 's': np.array(pieces[4][1], dtype=object)}, 7)
        assert (group['x'].shape[0], group['s'].shape[0]) == (30, 30)
        columns.flush()
        expected = np.concatenate([x for x, _ in pieces]).astype(np.float32)
        np.testing.assert_array_equal(group['x'][()], expected)
        assert list(group['s'].asstr()[()]) == [v for _, s in pieces for v in s]


def test_small_chunks_store_what_run_rows_computed(campaign, tmp_path: Path) -> None:
    """Runs split across many chunks (7 rows each) keep every value of every column."""
    terrains, _, files = campaign
    config = DatasetConfig(chunk_rows=7)
    build_dataset(files, terrains, tmp_path / 'small.h5', config=config)
    build_dataset(files, terrains, tmp_path / 'default.h5')
    _assert_same(_all_data(tmp_path / 'small.h5'), _all_data(tmp_path / 'default.h5'))
    cache = TerrainCache(terrains, default_terrain_loader(), 2)
    expected: dict[str, list[np.ndarray]] = {}
    for path in files:
        recording = read_recording(path)
        run_id = f'{recording.meta.run_id}@{recording.meta.date}'
        columns, _ = run_rows(recording, cache.get(recording.meta.terrain_id), config, run_id)
        for name, value in columns.items():
            expected.setdefault(name, []).append(value)
    with h5py.File(tmp_path / 'small.h5', 'r') as h5:
        assert h5['footholds/heightmap'].chunks == (7, 20, 20)
        stored = read_columns(h5)
    for name in ('heightmap', 'heightmap_raw_m', 'slip_m', 'foot_slip_m', 'run_id', 'foot_id'):
        want = np.concatenate(expected[name])
        want = want.astype(stored[name].dtype) if want.dtype != object else want.astype(str)
        np.testing.assert_array_equal(stored[name], want, err_msg=name)


def test_compare_lists_what_differs(campaign, tmp_path: Path) -> None:
    terrains, rec, _ = campaign
    one, two = tmp_path / 'one.h5', tmp_path / 'two.h5'
    build_dataset([rec], terrains, one)
    build_dataset([rec], terrains, two)
    timing_and_name = ('elapsed_s', 'output')
    assert dataset_differences(one, two, timing_and_name) == []
    assert any('last_report_json' in line for line in dataset_differences(one, two))
    with h5py.File(two, 'r+') as h5:
        h5['footholds/slip_m'][3] += 0.001
        h5['footholds/heightmap'].attrs['heightmap_scale_m'] = 0.05
    found = dataset_differences(one, two, timing_and_name)
    assert '/footholds/slip_m: values differ in 1 rows, first row 3' in found
    assert any(
        line.startswith('/footholds/heightmap: attribute heightmap_scale_m') for line in found
    )


def test_a_built_dataset_gives_the_robot_state_of_its_recordings(campaign, tmp_path: Path) -> None:
    from foothold_learning.dataset.reader import load_dataset
    from foothold_learning.state_inputs import STATE_FEATURE_NAMES

    terrains, rec, files = campaign
    build_dataset([rec], terrains, tmp_path / 'ds.h5')
    with h5py.File(tmp_path / 'ds.h5', 'r') as h5:
        assert h5.attrs['schema_version'] == 3
        assert h5['footholds/other_feet_position_m'].attrs['units'] == 'm'
    dataset = load_dataset(tmp_path / 'ds.h5')
    recording = read_recording(files[1])
    row = FOOTHOLDS_PER_RUN + 7  # foothold 7 of run 1, walking at yaw 0.3 on a level trunk
    named = dict(zip(STATE_FEATURE_NAMES, dataset.state[row]))
    foot = recording.footholds[7].foot_id
    assert named[f'foot_is_{foot}'] == 1.0
    assert named['roll_rad'] == pytest.approx(0.0, abs=1e-6)
    # the other feet stand where the synthetic crawl put them, relative to this foot, body frame
    offsets = {'LF': (0.3, 0.2), 'RF': (0.3, -0.2), 'LH': (-0.3, 0.2), 'RH': (-0.3, -0.2)}
    others = [f for f in ('LF', 'RF', 'LH', 'RH') if f != foot]
    for k, other in enumerate(others, start=1):
        expected = np.subtract(offsets[other], offsets[foot])
        got = (named[f'other_{k}_x_body_m'], named[f'other_{k}_y_body_m'])
        assert got == pytest.approx(expected, abs=0.08), other  # the body walks on meanwhile
    first = dataset.state[:3]  # the first footholds of a run do not know every foot yet
    assert np.isnan(first[:, 6:]).any() and np.isfinite(dataset.state[row]).all()
