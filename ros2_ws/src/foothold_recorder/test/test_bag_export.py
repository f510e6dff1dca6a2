"""`foothold bag export`: an old bag gains the viewer topics; its own messages stay as they are."""

from __future__ import annotations

from pathlib import Path

import pytest
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from synthetic_states import crawl_states

from foothold_msgs_py.run_files import recording_of
from foothold_recorder.bag import bag_metadata, read_bag
from foothold_recorder.precision import rounded
from foothold_recorder.recording import read_recording
from foothold_recorder.run_session import RecorderConfig, RecorderSession
from foothold_sim.robot_description import robot_urdf
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from process_supervisor.foothold_cli import main as foothold_cli

EXIT_USAGE = 2


@pytest.fixture
def old_run(tmp_path: Path) -> tuple[Path, Path]:
    """A run recorded without viewer topics and with the states in its bag (as before the
    viewer topics existed), and its terrains."""
    terrain_png = save_terrain(
        generate_terrain(TerrainConfig(size_px=257), seed=5), tmp_path / 'terrains'
    )
    session = RecorderSession(
        RecorderConfig(
            tmp_path / 'runs', terrain_dir=terrain_png.parent, viewer_topics=False, bag_states=True
        )
    )
    session.start(terrain_png.stem)
    for state in crawl_states(n_cycles=3):
        session.on_state(serialize_message(state))
    _, bag = session.stop('test').paths
    return bag, terrain_png.parent


def test_export_adds_the_viewer_topics_and_keeps_every_message(old_run, tmp_path, capsys):
    bag, terrains = old_run
    out = tmp_path / 'run_view.mcap'

    argv = ['bag', 'export', str(bag), '--out', str(out), '--terrains', str(terrains)]
    code = foothold_cli(argv)

    assert code == 0, capsys.readouterr().err
    printed = capsys.readouterr().out
    beside = recording_of(bag.parent, bag.stem)
    recording = read_recording(beside)
    assert f'footholds match {beside.name} ({len(recording.footholds)})' in printed
    source = [(m.topic, m.data, m.log_time_ns) for m in read_bag(bag)]
    copied = [
        (m.topic, m.data, m.log_time_ns) for m in read_bag(out) if m.topic in {'/quadruped_state'}
    ]
    assert copied == source
    assert bag_metadata(out) == bag_metadata(bag)
    with AnyReader([out]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        markers = {}
        for connection, _, raw in reader.messages():
            if connection.topic == '/footholds':
                for marker in reader.deserialize(raw, connection.msgtype).markers:
                    markers[marker.id] = marker
            elif connection.topic == '/robot_description':
                assert reader.deserialize(raw, connection.msgtype).data == robot_urdf()
    assert {'/tf', '/joint_states', '/robot_description', '/footholds', '/terrain'} <= set(counts)
    assert counts['/robot_description'] == 1
    assert sorted(markers) == [f.index for f in recording.footholds]
    for foothold in recording.footholds:
        position = markers[foothold.index].pose.position
        # the marker has the message's float64, the JSON the float32 it keeps (format 4)
        assert tuple(rounded([position.x, position.y, position.z])) == tuple(
            foothold.foot_position[0]
        )


def _refused(argv: list[str], capsys) -> str:
    code = foothold_cli(argv)
    err = capsys.readouterr().err.strip()
    assert code == EXIT_USAGE, err
    assert len(err.splitlines()) == 1
    return err


def test_bad_inputs_are_refused_with_one_line_and_nothing_written(old_run, tmp_path, capsys):
    bag, terrains = old_run
    out = tmp_path / 'out.mcap'
    missing = _refused(['bag', 'export', str(tmp_path / 'nope.mcap'), '--out', str(out)], capsys)
    assert 'no such bag' in missing
    not_a_bag = tmp_path / 'notes.mcap'
    not_a_bag.write_text('hello')
    assert 'not a complete MCAP bag' in _refused(
        ['bag', 'export', str(not_a_bag), '--out', str(out)], capsys
    )
    # Another terrain under the run's terrain id: not the one the run walked on.
    other = save_terrain(generate_terrain(TerrainConfig(size_px=257), seed=6), tmp_path / 'other')
    assert 'not the terrain the run walked on' in _refused(
        ['bag', 'export', str(bag), '--out', str(out), '--terrains', str(other.parent)], capsys
    )
    assert not out.exists()
    out.write_bytes(b'keep me')
    assert 'never overwrites' in _refused(['bag', 'export', str(bag), '--out', str(out)], capsys)
    assert out.read_bytes() == b'keep me'
    viewed = tmp_path / 'viewed.mcap'
    assert foothold_cli(['bag', 'export', str(bag), '--out', str(viewed)]) == 0
    assert 'no /terrain cloud' in capsys.readouterr().out
    again = _refused(['bag', 'export', str(viewed), '--out', str(tmp_path / 'again.mcap')], capsys)
    assert 'already has the viewer topics' in again
    assert not (tmp_path / 'again.mcap').exists()
    assert not list(tmp_path.glob('.*.partial'))
