"""The recorder's session without a graph: start/stop rules, drop counting, bag-alone reads."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import Twist, Vector3
from rclpy.serialization import serialize_message

from foothold_msgs.msg import QuadrupedState
from foothold_msgs_py.quadruped_state_cdr import decode_quadruped_state, encode_quadruped_state
from foothold_recorder.bag import bag_metadata, bag_topics, partial_path, read_bag
from foothold_recorder.bag_recording import FOOT_POSITION_FIELD, read_bag_as_recording
from foothold_recorder.errors import BagFormatError, RecorderBehind, RequestRefused
from foothold_recorder.recording import read_recording
from foothold_recorder.run_session import RecorderConfig, RecorderSession
from foothold_recorder.topic_names import CMD_VEL_TOPIC, STATE_TOPIC
from foothold_sim.terrain import TerrainConfig, generate_terrain
from foothold_sim.terrain_io import save_terrain

SWING_SAMPLES = 20  # 0.2 s at 100 Hz: a swing, longer than the stance rule's minimum


def states(n: int, swing_every: int = 30) -> list[QuadrupedState]:
    """n samples at 100 Hz; the LF foot swings for the last SWING_SAMPLES of every
    `swing_every` samples."""
    out = []
    for i in range(1, n + 1):
        msg = QuadrupedState()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i * 10_000_000, 1_000_000_000)
        msg.sequence = i
        msg.joint_positions = msg.joint_velocities = msg.joint_efforts = [0.0] * 12
        for foot, foot_id in zip(msg.feet, ('LF', 'RF', 'LH', 'RH')):
            foot.foot_id = foot_id
            swinging = i % swing_every >= swing_every - SWING_SAMPLES
            foot.in_contact = not (foot_id == 'LF' and swinging)
            foot.contact_position.x = 0.0001 * i
        out.append(msg)
    return out


def test_stop_while_idle_and_start_twice_are_refused(tmp_path: Path):
    session = RecorderSession(RecorderConfig(tmp_path))
    with pytest.raises(RequestRefused, match='not recording'):
        session.stop('x')
    run_id = session.start('terrain_000')
    with pytest.raises(RequestRefused, match=f'already recording {run_id}'):
        session.start('terrain_000')
    assert session.recording


def test_unknown_terrain_is_refused_when_a_terrain_dir_is_given(tmp_path: Path):
    (tmp_path / 'terrain_001.png').write_bytes(b'')
    session = RecorderSession(RecorderConfig(tmp_path / 'out', terrain_dir=tmp_path))
    with pytest.raises(RequestRefused, match="unknown terrain_id 'terrain_002'"):
        session.start('terrain_002')
    with pytest.raises(RequestRefused, match='not a terrain identifier'):
        session.start('')
    assert session.start('terrain_001')


def test_sequence_gaps_are_counted_as_drops(tmp_path: Path):
    session = RecorderSession(RecorderConfig(tmp_path))
    session.start('terrain_000')
    stream = states(100)
    for msg in stream[:40] + stream[45:]:  # five messages lost
        session.on_state(serialize_message(msg))
    result = session.stop('done')
    assert result.dropped == 5
    assert read_recording(result.paths[0]).meta.message_drops == {'sequence_gap': 5}


def test_unhealthy_states_are_bagged_but_not_recorded_as_footholds(tmp_path: Path):
    session = RecorderSession(RecorderConfig(tmp_path))
    session.start('terrain_000')
    stream = states(30)
    for msg in stream[20:]:
        msg.status = QuadrupedState.STATUS_EXPLODED
    for msg in stream:
        session.on_state(serialize_message(msg))
    result = session.stop('sim_unhealthy')
    recording = read_recording(result.paths[0])
    assert len(recording.global_track.timestamps) == 20
    assert recording.meta.message_drops == {'unhealthy_state': 10}


def test_undecodable_states_are_counted_and_the_run_goes_on(tmp_path: Path):
    session = RecorderSession(RecorderConfig(tmp_path))
    session.start('terrain_000')
    stream = [serialize_message(msg) for msg in states(30)]
    stream[10] = stream[10][:40]  # cut short
    stream[11] = b'\x00\x00' + stream[11][2:]  # big-endian header
    for data in stream:
        session.on_state(data)
    recording = read_recording(session.stop('done').paths[0])
    assert len(recording.global_track.timestamps) == 28
    assert recording.meta.message_drops == {'undecodable_state': 2, 'sequence_gap': 2}


def test_files_have_final_names_only_after_stop(tmp_path: Path):
    session = RecorderSession(RecorderConfig(tmp_path))
    run_id = session.start('terrain_000')
    for msg in states(20):
        session.on_state(serialize_message(msg))
    assert not (tmp_path / f'{run_id}.mcap').exists()
    assert partial_path(tmp_path / f'{run_id}.mcap').exists()
    assert not (tmp_path / f'{run_id}.json.gz').exists()
    result = session.stop('done')
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in result.paths)


def test_bag_alone_gives_the_same_recording_as_the_json(tmp_path: Path):
    session = RecorderSession(RecorderConfig(tmp_path, bag_states=True))
    session.start('terrain_004', 'seed3_run0001')
    for msg in states(200):
        session.on_state(serialize_message(msg))
    json_path, bag_path = session.stop('feet_in_air').paths
    from_json, from_bag = read_recording(json_path), read_bag_as_recording(bag_path)
    assert len(from_json.footholds) >= 10
    assert from_bag.footholds == from_json.footholds
    assert from_bag.global_track == from_json.global_track
    assert (from_bag.meta.terrain_id, from_bag.meta.stop_reason, from_bag.meta.run_id) == (
        'terrain_004',
        'feet_in_air',
        from_json.meta.run_id,
    )


def test_the_default_bag_leaves_the_state_stream_to_the_json(tmp_path: Path):
    """No duplicated stream: the bag holds /cmd_vel (and the viewer topics), the JSON the
    states; rebuilding the run from such a bag is refused with a line that says what to read."""
    session = RecorderSession(RecorderConfig(tmp_path))
    session.start('terrain_004', 'seed3_run0001')
    session.on_cmd_vel(serialize_message(Twist(linear=Vector3(x=0.1))))
    for msg in states(200):
        session.on_state(serialize_message(msg))
    json_path, bag_path = session.stop('feet_in_air').paths
    topics = bag_topics(bag_path)
    assert STATE_TOPIC not in topics and CMD_VEL_TOPIC in topics
    recording = read_recording(json_path)
    assert recording.meta.message_counts[STATE_TOPIC] == 200
    assert len(recording.global_track.timestamps) == 200 and len(recording.footholds) >= 10
    with pytest.raises(BagFormatError, match='read that file instead'):
        read_bag_as_recording(bag_path)


def test_run_meta_binds_the_terrain_by_its_png_sha256(tmp_path: Path):
    terrain = generate_terrain(TerrainConfig(size_px=65), seed=2, terrain_id='terrain_007')
    sidecar = json.loads(save_terrain(terrain, tmp_path / 'terrains').read_text())
    session = RecorderSession(
        RecorderConfig(tmp_path / 'out', terrain_dir=tmp_path / 'terrains', bag_states=True)
    )
    session.start('terrain_007')
    for msg in states(50):
        session.on_state(serialize_message(msg))
    json_path, bag_path = session.stop('done').paths
    expected = {
        'png_sha256': sidecar['png_sha256'],
        'width_px': 65,
        'height_px': 65,
        'resolution_m': 0.01,
    }
    assert read_recording(json_path).meta.terrain == expected
    assert (
        json.loads(gzip.decompress(json_path.read_bytes()))[read_recording(json_path).key]['meta'][
            'terrain'
        ]['png_sha256']
        == sidecar['png_sha256']
    )
    assert read_bag_as_recording(bag_path).meta.terrain == expected


def _as_format_1_bag(bag: Path, out: Path) -> Path:
    """The same run as a bag of recording format 1: FootState without foot_position."""
    from mcap.writer import Writer

    with open(out, 'wb') as stream:
        writer = Writer(stream)
        writer.start(profile='ros2', library='test')
        channels = {}
        for message in read_bag(bag):
            if message.topic not in channels:
                schema = message.schema_text.replace(f'{FOOT_POSITION_FIELD} ', '# was: ')
                channels[message.topic] = writer.register_channel(
                    message.topic,
                    'cdr',
                    writer.register_schema(message.type_name, 'ros2msg', schema.encode()),
                )
            data = message.data
            if message.topic == '/quadruped_state':
                data = encode_quadruped_state(
                    decode_quadruped_state(data), with_foot_position=False
                )
            writer.add_message(
                channels[message.topic], message.log_time_ns, data, message.log_time_ns
            )
        for name, record in bag_metadata(bag).items():
            writer.add_metadata(name, {k: v for k, v in record.items() if k != 'terrain'})
        writer.finish()
    return out


def test_format_1_bag_loads_with_the_ball_centre_absent(tmp_path: Path):
    session = RecorderSession(RecorderConfig(tmp_path, bag_states=True))
    session.start('terrain_004')
    stream = states(120)
    for i, msg in enumerate(stream):
        for foot in msg.feet:
            foot.foot_position.x, foot.foot_position.z = 0.0001 * i, 0.025
        session.on_state(serialize_message(msg))
    json_path, bag_path = session.stop('done').paths
    new = read_bag_as_recording(bag_path)
    assert all(f.foot_centre is not None for f in new.footholds)
    assert new.footholds[3].foot_centre[0, 2] == np.float32(0.025)
    old = read_bag_as_recording(_as_format_1_bag(bag_path, tmp_path / 'old.mcap'))
    assert [f.foot_centre for f in old.footholds] == [None] * len(new.footholds)
    for before, after in zip(new.footholds, old.footholds, strict=True):
        np.testing.assert_array_equal(before.foot_position, after.foot_position)
        np.testing.assert_array_equal(before.force_profile, after.force_profile)
    assert old.meta.terrain is None


def test_stop_at_a_stamp_leaves_later_states_out_of_json_and_bag(tmp_path: Path):
    """The supervisor ends a run at the state it judged, whatever arrived after it."""

    def record(n: int, root: Path):
        session = RecorderSession(RecorderConfig(root, bag_states=True))
        session.start('terrain_000')
        for msg in states(n):
            session.on_state(serialize_message(msg))
        return session.stop('no_movement', end_stamp_s=1.5)  # the state of sample 150

    short, long = record(160, tmp_path / 'a'), record(200, tmp_path / 'b')
    recordings = [read_recording(r.paths[0]) for r in (short, long)]
    assert recordings[0].footholds == recordings[1].footholds
    assert recordings[0].global_track == recordings[1].global_track
    assert recordings[0].global_track.timestamps[-1] == pytest.approx(1.5)
    assert recordings[1].meta.extra['messages_after_end'] == 50
    assert read_bag_as_recording(long.paths[1]).global_track == recordings[1].global_track


def test_stop_before_the_end_state_arrived_is_refused_and_changes_nothing(tmp_path: Path):
    session = RecorderSession(RecorderConfig(tmp_path))
    session.start('terrain_000')
    stream = states(200)
    for msg in stream[:100]:
        session.on_state(serialize_message(msg))
    with pytest.raises(RecorderBehind, match='has not arrived yet'):
        session.stop('roll_pitch', end_stamp_s=1.5)
    assert session.recording
    for msg in stream[100:]:
        session.on_state(serialize_message(msg))
    recording = read_recording(session.stop('roll_pitch', end_stamp_s=1.5).paths[0])
    assert len(recording.global_track.timestamps) == 150


def test_states_up_to_the_start_stamp_belong_to_the_run_before(tmp_path: Path):
    session = RecorderSession(RecorderConfig(tmp_path))
    session.start('terrain_000', start_stamp_s=0.5)
    for msg in states(100):
        session.on_state(serialize_message(msg))
    recording = read_recording(session.stop('done').paths[0])
    assert recording.global_track.timestamps[0] == pytest.approx(0.51)
    assert recording.meta.message_drops == {}


def test_reproducible_runs_are_named_by_label_and_a_cut_run_is_dropped(tmp_path: Path):
    session = RecorderSession(RecorderConfig(tmp_path, reproducible=True))
    assert session.start('terrain_000', 'r000007') == 'run_r000007_terrain_000'
    for msg in states(50):
        session.on_state(serialize_message(msg))
    session.stop('done')
    session.start('terrain_000', 'r000008')
    for msg in states(50):
        session.on_state(serialize_message(msg))
    assert session.close_if_recording('shutdown').footholds == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        'run_r000007_terrain_000.json.gz',
        'run_r000007_terrain_000.mcap',
    ]


def test_unusable_output_dir_raises_an_error_not_an_exit() -> None:
    """Library code raises; only the node (the shell) turns it into an exit."""
    from foothold_recorder.errors import OutputDirError

    with pytest.raises(OutputDirError, match='cannot create output_dir'):
        RecorderSession(RecorderConfig(output_dir='/proc/foothold_no_such_dir'))


def test_swing_targets_reach_the_next_foothold_of_their_foot(tmp_path: Path):
    session = RecorderSession(RecorderConfig(tmp_path))
    session.start('terrain_000')
    stream = states(100)  # LF swings 0.10-0.29 s, lands at 0.30 s, swings again at 0.40 s
    for msg in stream[:15]:
        session.on_state(serialize_message(msg))
    session.on_swing_target('LF', 0.15, (0.1, 0.2, 0.03), (0.12, 0.2, 0.03))
    session.on_swing_target('LF', float('nan'), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))  # refused
    for msg in stream[15:]:
        session.on_state(serialize_message(msg))
    recording = read_recording(session.stop('done').paths[0])
    lf = [f for f in recording.footholds if f.foot_id == 'LF']
    starts = [f.timestamps[0] for f in lf if f.commanded_target is not None]
    assert starts == [pytest.approx(0.3)]
    targeted = next(f for f in lf if f.commanded_target is not None)
    np.testing.assert_array_equal(targeted.nominal_target, (0.1, 0.2, 0.03))
    np.testing.assert_array_equal(targeted.commanded_target, (0.12, 0.2, 0.03))
    assert recording.meta.message_drops == {'swing_target_invalid': 1}
    assert recording.meta.message_counts['/swing_target'] == 1
