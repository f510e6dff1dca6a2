"""Old recordings still build: a format-2 file cut at every contact change gives the rows of
the format-3 file of the same run; schema-2 datasets still read; targets reach the dataset."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from foothold_learning.dataset import build_dataset
from foothold_learning.dataset.reader import load_dataset
from foothold_msgs_py.quadruped_state_cdr import FootView
from foothold_recorder.recording import RunRecorder, write_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain

DATE = '2026-01-01T00:00:00.000+00:00'
FEET = ('LF', 'RF', 'LH', 'RH')
DT_S = 0.01
SWING = 30  # samples: 0.3 s


def _record(terrain, **kwargs) -> RunRecorder:
    """A crawl on `terrain` whose LF flickers (2 samples) in the middle of each stance."""
    recorder = RunRecorder(terrain.terrain_id, 'r', date=DATE, **kwargs)
    for i in range(12 * SWING):
        feet = []
        for j, foot in enumerate(FEET):
            phase = (i - j * SWING) % (4 * SWING)
            down = phase >= SWING
            if foot == 'LF' and phase in (70, 71):
                down = False
            x, y = -0.3 + 0.3 * (j % 2) + 1e-4 * i, 0.2 - 0.4 * (j // 2)
            z = float(terrain.height_at(x, y))
            feet.append(
                FootView(
                    foot,
                    down,
                    (x, y, z),
                    (x, y, z + 0.025),
                    (0.0, 0.0, 0.0, 1.0),
                    (0.0, 0.0, 70.0 if down else 0.0),
                    (0.0, 0.0, 0.0),
                )
            )
        if i % (4 * SWING) == 0:
            recorder.add_swing_target('RF', i * DT_S, (0.0, -0.2, 0.03), (0.02, -0.2, 0.03))
        recorder.add_sample(
            i * DT_S, (0, 0, 0.45), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0), 0.1, 0.0, feet
        )
    return recorder


def _as_format_2(path: Path) -> Path:
    """The file as the recorder of format 2 wrote it (no targets, version 2)."""
    document = json.loads(path.read_text())
    body = next(iter(document.values()))
    body['meta']['format_version'] = 2
    for foothold in body['footholds'].values():
        foothold.pop('nominal_target', None)
        foothold.pop('commanded_target', None)
    path.write_text(json.dumps(document))
    return path


def test_an_old_recording_builds_to_the_rows_of_one_foothold_per_stance(tmp_path) -> None:
    terrain = generate_terrain(TerrainConfig(size_px=201), seed=2, terrain_id='t_a')
    save_terrain(terrain, tmp_path / 'terrains')
    for name in ('new', 'old'):
        (tmp_path / name).mkdir()
    new = write_recording(tmp_path / 'new' / 'run.json', _record(terrain).finish('done'))
    cut = _record(terrain, stance_min_air_s=0.0).finish('done')
    old = _as_format_2(write_recording(tmp_path / 'old' / 'run.json', cut))
    assert len(cut.footholds) > len(_record(terrain).finish('done').footholds)
    build_dataset([new.parent], tmp_path / 'terrains', tmp_path / 'new.h5')
    build_dataset([old.parent], tmp_path / 'terrains', tmp_path / 'old.h5')
    with h5py.File(tmp_path / 'new.h5') as a, h5py.File(tmp_path / 'old.h5') as b:
        assert a.attrs['schema_version'] == b.attrs['schema_version'] == 3
        rows_a, rows_b = a['footholds'], b['footholds']
        for name in ('foot_slip_m', 'slip_m', 'failure', 'heightmap', 'touchdown_time_s'):
            np.testing.assert_array_equal(rows_a[name][()], rows_b[name][()], err_msg=name)
        # A joined stance keeps the index of its first segment in the old file.
        old_index = rows_b['foothold_index'][()]
        assert np.all(np.diff(old_index) > 0) and old_index[-1] > rows_a['foothold_index'][-1]
        commanded = rows_a['commanded_target_m'][()]
        has = np.isfinite(commanded).all(axis=1)
        assert has.sum() >= 2  # the RF stances after a swing target
        np.testing.assert_array_equal(commanded[has], [[0.02, -0.2, 0.03]] * int(has.sum()))
        assert np.isnan(rows_b['commanded_target_m'][()]).all()  # format 2 has none


def test_a_schema_2_dataset_still_reads_without_the_outcome_label(tmp_path) -> None:
    terrain = generate_terrain(TerrainConfig(size_px=201), seed=2, terrain_id='t_a')
    save_terrain(terrain, tmp_path / 'terrains')
    (tmp_path / 'rec').mkdir()
    write_recording(tmp_path / 'rec' / 'run.json', _record(terrain).finish('done'))
    path = tmp_path / 'd.h5'
    build_dataset([tmp_path / 'rec'], tmp_path / 'terrains', path)
    with h5py.File(path, 'a') as handle:  # as the builder of schema 2 wrote it
        handle.attrs['schema_version'] = 2
        for name in ('failure', 'failure_cause', 'nominal_target_m', 'commanded_target_m'):
            del handle['footholds'][name]
    dataset = load_dataset(path)
    assert dataset.failure is None and len(dataset) > 0
    assert dataset.target == 'foot'
