"""The recorder node in a real graph: service misuse, and record -> replay -> same footholds."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

from rclpy.serialization import serialize_message
from ros_graph import GraphHarness
from synthetic_states import crawl_states

from foothold_msgs.srv import StartRecording, StopRecording
from foothold_msgs_py.run_files import recording_path, recording_suffix, run_suffix
from foothold_recorder.recording import read_recording
from foothold_recorder.run_session import RecorderConfig, RecorderSession
from foothold_testing.graph_calls import BAG_PLAYER, call, start_recorder
from foothold_testing.synthetic_recordings import without_swing_targets


def test_service_misuse_answers_false_and_changes_nothing(
    ros_graph: GraphHarness, ros_node, tmp_path: Path
):
    out, terrains = tmp_path / 'out', tmp_path / 'terrains'
    terrains.mkdir()
    (terrains / 'terrain_000.png').write_bytes(b'')
    start_recorder(ros_graph, out, terrains)

    stop = call(ros_node, StopRecording, 'stop_recording', StopRecording.Request(reason='x'))
    assert not stop.success and 'not recording' in stop.message

    unknown = call(
        ros_node,
        StartRecording,
        'start_recording',
        StartRecording.Request(terrain_id='terrain_999'),
    )
    assert not unknown.success and 'unknown terrain_id' in unknown.message

    first = call(
        ros_node,
        StartRecording,
        'start_recording',
        StartRecording.Request(terrain_id='terrain_000'),
    )
    assert first.success and first.recording_id
    second = call(
        ros_node,
        StartRecording,
        'start_recording',
        StartRecording.Request(terrain_id='terrain_000'),
    )
    assert not second.success and first.recording_id in second.message

    done = call(
        ros_node, StopRecording, 'stop_recording', StopRecording.Request(reason='test_done')
    )
    assert done.success, ros_graph.log('recorder')
    assert sorted(run_suffix(Path(p).name) for p in done.paths_written) == ['.json.gz', '.mcap']
    assert sorted(p.name for p in out.iterdir()) == sorted(
        Path(p).name for p in done.paths_written
    )  # one run, nothing else, no temp files
    assert read_recording(Path(done.paths_written[0])).meta.stop_reason == 'test_done'


def record_offline(out: Path) -> Path:
    """The 'original' run: the recorder's own session fed directly with a known stream, the
    states in its bag too (the bag is replayed)."""
    session = RecorderSession(RecorderConfig(out, bag_states=True))
    session.start('terrain_000')
    for state in crawl_states():
        session.on_state(serialize_message(state))
    result = session.stop('original')
    return next(p for p in result.paths if p.suffix == '.mcap')


def test_replayed_bag_gives_the_same_footholds(ros_graph: GraphHarness, ros_node, tmp_path: Path):
    original_bag = record_offline(tmp_path / 'original')
    original = read_recording(recording_path(original_bag.parent, original_bag.stem))
    assert len(original.footholds) >= 10

    replay_out = tmp_path / 'replay'
    start_recorder(ros_graph, replay_out)
    started = call(
        ros_node,
        StartRecording,
        'start_recording',
        StartRecording.Request(terrain_id='terrain_000'),
    )
    assert started.success
    player = ros_graph.start(
        'bag_player', [BAG_PLAYER, '--ros-args', '-p', f'bag:={original_bag}', '-p', 'rate:=0.0']
    )
    assert player.wait(timeout=60) == 0, ros_graph.log('bag_player')
    stopped = call(
        ros_node, StopRecording, 'stop_recording', StopRecording.Request(reason='replayed')
    )
    assert stopped.success, ros_graph.log('recorder')

    replayed = read_recording(
        next(p for p in map(Path, stopped.paths_written) if recording_suffix(p.name))
    )
    assert replayed.footholds == without_swing_targets(original.footholds)
    assert replayed.meta.message_drops == {}
    replayed_path = Path(stopped.paths_written[0])
    with gzip.open(replayed_path, 'rt') as f:
        assert json.load(f)  # plain JSON for any consumer, once decompressed
    assert replayed_path.exists()
