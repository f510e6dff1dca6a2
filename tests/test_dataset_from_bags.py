"""A run's bag alone builds the same dataset rows as its JSON; a run is never read twice."""

from __future__ import annotations

import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from synthetic_states import crawl_states

from foothold_learning.dataset import build_dataset
from foothold_msgs_py.run_files import bag_path, find_recordings, run_stem
from foothold_recorder.run_session import RecorderConfig, RecorderSession
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain

COMPARED = (
    'slip_m',
    'foot_slip_m',
    'has_foot_centre',
    'heightmap',
    'foot_id',
    'foothold_index',
    'touchdown_position_m',
    'foot_touchdown_position_m',
)


def record_runs(out: Path, terrain_png: Path, count: int = 2) -> None:
    """Runs written by the recorder's own session, JSON and MCAP (with the states) side by
    side."""
    terrain_id = terrain_png.stem
    session = RecorderSession(RecorderConfig(out, terrain_dir=terrain_png.parent, bag_states=True))
    for _ in range(count):
        session.start(terrain_id)
        for state in crawl_states(n_cycles=4):
            session.on_state(serialize_message(state))
        session.stop('test')


def rows(path: Path) -> dict[str, np.ndarray]:
    with h5py.File(path) as file:
        return {name: file['footholds'][name][()] for name in COMPARED}


@pytest.mark.slow
def test_bags_alone_build_the_rows_of_the_json_recordings(tmp_path: Path):
    terrain_png = save_terrain(
        generate_terrain(TerrainConfig(size_px=257), seed=3), tmp_path / 'terrains'
    )
    both = tmp_path / 'both'
    record_runs(both, terrain_png)
    bags_only = tmp_path / 'bags_only'
    bags_only.mkdir()
    for bag in both.glob('*.mcap'):
        shutil.copy(bag, bags_only / bag.name)

    from_both = build_dataset([both], terrain_png.parent, tmp_path / 'both.h5')
    from_bags = build_dataset([bags_only], terrain_png.parent, tmp_path / 'bags.h5')

    assert from_both.footholds_in == from_bags.footholds_in > 0  # each run read once
    assert from_both.warnings == from_bags.warnings == []  # both bound to their terrain
    expected, actual = rows(tmp_path / 'both.h5'), rows(tmp_path / 'bags.h5')
    for name in COMPARED:
        np.testing.assert_array_equal(actual[name], expected[name], err_msg=name)
    assert actual['has_foot_centre'].all()


def test_a_truncated_json_is_recovered_from_its_bag(tmp_path: Path):
    """Recovery instead of loss: the run's bag rebuilds the run its cut JSON lost."""
    terrain_png = save_terrain(
        generate_terrain(TerrainConfig(size_px=257), seed=3), tmp_path / 'terrains'
    )
    runs = tmp_path / 'runs'
    record_runs(runs, terrain_png)
    intact = build_dataset([runs], terrain_png.parent, tmp_path / 'intact.h5')
    cut = next(find_recordings(runs))
    cut.write_bytes(cut.read_bytes()[: cut.stat().st_size // 2])

    report = build_dataset([runs], terrain_png.parent, tmp_path / 'recovered.h5')

    assert report.inputs_read == 2 and not report.skipped
    assert len(report.recovered) == 1 and cut.name in report.recovered[0]
    assert bag_path(runs, run_stem(cut.name)).name in report.recovered[0]
    assert '1 recovered from their bag' in report.summary()
    assert report.footholds_in == intact.footholds_in
    expected, actual = rows(tmp_path / 'intact.h5'), rows(tmp_path / 'recovered.h5')
    for name in COMPARED:
        np.testing.assert_array_equal(
            np.sort(actual[name], axis=0), np.sort(expected[name], axis=0), err_msg=name
        )
