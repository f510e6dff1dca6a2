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


def test_campaign_files_follow_the_umask_too(tmp_path: Path):
    """campaign.json and campaign.lock were created 0644 whatever the umask."""
    from process_supervisor.campaign import Campaign

    old = os.umask(0o002)  # a group-shared campaign folder: 0664 expected, not 0644
    try:
        with Campaign.open(tmp_path / 'campaign', argv=['collect']) as campaign:
            campaign.events.emit('test')
        files = [p for p in (tmp_path / 'campaign').rglob('*') if p.is_file()]
        modes = {p.name: oct(_mode(p)) for p in files}
        assert {'campaign.json', 'campaign.lock', 'events.jsonl'} <= set(modes), modes
        assert set(modes.values()) == {oct(usual_file_mode())}, modes
    finally:
        os.umask(old)
