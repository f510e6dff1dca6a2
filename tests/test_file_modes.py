"""One file-mode policy for every output (docs/reliability.md): 0666 minus the umask."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from rclpy.serialization import serialize_message
from synthetic_states import crawl_states

from foothold_learning.dataset import build_dataset
from foothold_msgs_py.file_mode import usual_file_mode
from foothold_recorder.run_session import RecorderConfig, RecorderSession
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain


def _mode(path: Path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_terrains_recordings_bags_and_datasets_share_one_mode(tmp_path: Path):
    terrain_json = save_terrain(
        generate_terrain(TerrainConfig(size_px=257), seed=3), tmp_path / 'terrains'
    )
    session = RecorderSession(RecorderConfig(tmp_path / 'runs'))
    session.start(terrain_json.stem)
    for state in crawl_states(n_cycles=2):
        session.on_state(serialize_message(state))
    result = session.stop('test')
    dataset = tmp_path / 'ds.h5'
    build_dataset([tmp_path / 'runs'], terrain_json.parent, dataset)

    outputs = [terrain_json, terrain_json.with_suffix('.png'), *result.paths, dataset]
    modes = {path.suffix: oct(_mode(path)) for path in outputs}
    assert set(modes.values()) == {oct(usual_file_mode())}, modes
