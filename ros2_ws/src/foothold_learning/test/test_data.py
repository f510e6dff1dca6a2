"""Loading the contract HDF5: fields, checksum, clear errors, filters chosen by name."""

from __future__ import annotations

import hashlib

import h5py
import numpy as np
import pytest

from foothold_learning.dataset.reader import FILTER_NAMES, filter_counts, filter_mask, load_dataset
from foothold_learning.errors import DatasetError
from foothold_testing.synthetic_datasets import SyntheticConfig, make_synthetic, write_synthetic

SMALL = SyntheticConfig(n_terrains=2, runs_per_terrain=3, seed=3)


@pytest.fixture()
def small_file(tmp_path):
    """A small contract-conforming dataset file."""
    return write_synthetic(tmp_path / 'small.h5', SMALL)


def test_load_returns_every_contract_column_and_a_file_sha256(small_file):
    expected = make_synthetic(SMALL)
    dataset = load_dataset(small_file)
    assert len(dataset) == expected['slip_m'].size
    np.testing.assert_array_equal(dataset.heightmap, expected['heightmap'])
    np.testing.assert_array_equal(dataset.run_id, expected['run_id'])
    np.testing.assert_array_equal(dataset.terrain_id, expected['terrain_id'])
    assert dataset.filter_names == FILTER_NAMES
    assert dataset.heightmap_scale_m == pytest.approx(0.06)
    assert dataset.sha256 == hashlib.sha256(small_file.read_bytes()).hexdigest()
    assert dataset.builder_version == 'synthetic-1'


def test_missing_field_error_names_the_field_and_builder_version(small_file):
    with h5py.File(small_file, 'a') as handle:
        del handle['footholds/heightmap_raw_m']
    with pytest.raises(DatasetError, match=r'heightmap_raw_m is missing.*synthetic-1'):
        load_dataset(small_file)


def test_wrong_row_count_is_reported_with_shapes(small_file):
    with h5py.File(small_file, 'a') as handle:
        del handle['footholds/slip_m']
        handle['footholds/slip_m'] = np.zeros(3, dtype=np.float32)
    with pytest.raises(DatasetError, match='expected'):
        load_dataset(small_file)


def test_missing_file_and_non_hdf5_file_raise_a_clear_error(tmp_path):
    with pytest.raises(DatasetError, match='does not exist'):
        load_dataset(tmp_path / 'nope.h5')
    (tmp_path / 'text.h5').write_text('not hdf5')
    with pytest.raises(DatasetError, match='not a readable HDF5'):
        load_dataset(tmp_path / 'text.h5')


def test_filters_are_chosen_by_name_and_unknown_names_rejected(small_file):
    dataset = load_dataset(small_file)
    flags = dataset.filter_flags
    np.testing.assert_array_equal(filter_mask(dataset), flags == 0)
    np.testing.assert_array_equal(filter_mask(dataset, ['after_slip']), (flags & 4) == 0)
    np.testing.assert_array_equal(filter_mask(dataset, []), np.ones(flags.size, bool))
    assert filter_counts(dataset)['first_last'] == int(((flags & 1) != 0).sum())
    with pytest.raises(DatasetError, match='unknown filter'):
        filter_mask(dataset, ['no_such_filter'])


@pytest.mark.slow
def test_the_real_builder_output_loads(tmp_path):
    builder = pytest.importorskip('foothold_learning.dataset')
    synthetic = pytest.importorskip('foothold_testing.synthetic_recordings')
    recording_io = pytest.importorskip('foothold_recorder.recording')
    terrain_io = pytest.importorskip('foothold_sim.terrain')
    terrain = terrain_io.generate_terrain(
        terrain_io.TerrainConfig(size_px=201), seed=0, terrain_id='t_a'
    )
    terrain_io.save_terrain(terrain, tmp_path / 'terrains')
    rng = np.random.default_rng(0)
    files = []
    for r in range(2):
        recording = synthetic.synthetic_recording(
            't_a',
            f'run-{r}',
            f'2024-05-01T12:00:0{r}.000+00:00',
            24,
            rng,
            start_xy=(-0.4, -0.2 + 0.3 * r),
            yaw_rad=0.4 * r,
            terrain=terrain,
        )
        files.append(
            recording_io.write_recording(
                tmp_path / recording_io.default_filename(recording.meta), recording
            )
        )
    builder.build_dataset(files, tmp_path / 'terrains', tmp_path / 'built.h5')
    dataset = load_dataset(tmp_path / 'built.h5')
    assert len(dataset) > 0 and len(set(dataset.run_id)) == 2
    assert set(dataset.terrain_id) == {'t_a'}
    assert dataset.heightmap.shape[1:] == (20, 20)
    assert dataset.filter_names == FILTER_NAMES
    assert dataset.pixel_pitch_m == pytest.approx(0.01)
    centre = dataset.heightmap[:, 10, 10]
    np.testing.assert_allclose(centre, 0.5, atol=1e-6)
