"""MCAP bags: write -> read round trip, rosbag2 conventions, independent read with rosbags."""

from __future__ import annotations

from pathlib import Path

import pytest
from geometry_msgs.msg import Twist
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.highlevel import AnyReader

from foothold_msgs.msg import QuadrupedState
from foothold_recorder.bag import BagWriter, TopicInfo, bag_topics, partial_path, read_bag
from foothold_recorder.errors import BagFormatError, RecordingExistsError
from foothold_recorder.message_definitions import message_definition

TOPICS = {
    'quadruped_state': TopicInfo('/quadruped_state', 'foothold_msgs/msg/QuadrupedState'),
    'cmd_vel': TopicInfo('/cmd_vel', 'geometry_msgs/msg/Twist'),
}


def make_state(i: int) -> QuadrupedState:
    msg = QuadrupedState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = i // 100, (i % 100) * 10_000_000
    msg.header.frame_id = 'world'
    msg.sequence = i
    msg.body_pose.position.x = 0.01 * i
    msg.joint_names = [f'LF_J{j}' for j in range(12)]
    msg.joint_positions = [0.1 * j + i for j in range(12)]
    msg.joint_velocities = [0.01 * j for j in range(12)]
    msg.joint_efforts = [-1.0 * j for j in range(12)]
    for foot, foot_id in zip(msg.feet, ('LF', 'RF', 'LH', 'RH')):
        foot.foot_id = foot_id
        foot.in_contact = i % 2 == 0
        foot.contact_force.z = 50.0 + i
    return msg


def write_bag(path: Path, n: int = 50) -> list[QuadrupedState]:
    states = [make_state(i) for i in range(n)]
    with BagWriter(path, TOPICS) as writer:
        for i, state in enumerate(states):
            writer.write('/quadruped_state', serialize_message(state), 10_000_000 * i)
        twist = Twist()
        twist.linear.x = 0.15
        writer.write('/cmd_vel', serialize_message(twist), 5)
    return states


def test_round_trip_gives_the_same_messages(tmp_path: Path):
    path = tmp_path / 'run.mcap'
    states = write_bag(path)
    messages = list(read_bag(path))
    read_states = [
        deserialize_message(m.data, QuadrupedState)
        for m in messages
        if m.topic == '/quadruped_state'
    ]
    assert read_states == states
    assert [m.log_time_ns for m in messages] == sorted(m.log_time_ns for m in messages)
    assert bag_topics(path) == {
        '/quadruped_state': 'foothold_msgs/msg/QuadrupedState',
        '/cmd_vel': 'geometry_msgs/msg/Twist',
    }


def test_independent_reader_decodes_custom_types(tmp_path: Path):
    path = tmp_path / 'run.mcap'
    write_bag(path, n=20)
    with AnyReader([path]) as reader:
        connections = {c.topic: c for c in reader.connections}
        assert connections['/quadruped_state'].msgtype == 'foothold_msgs/msg/QuadrupedState'
        decoded = [
            reader.deserialize(raw, conn.msgtype)
            for conn, _, raw in reader.messages(connections=[connections['/quadruped_state']])
        ]
    assert len(decoded) == 20
    assert decoded[7].sequence == 7
    assert decoded[7].feet[3].foot_id == 'RH'
    assert decoded[7].feet[0].contact_force.z == pytest.approx(57.0)


def test_channels_carry_rosbag2_metadata(tmp_path: Path):
    from mcap.reader import make_reader

    path = tmp_path / 'run.mcap'
    write_bag(path, n=3)
    with open(path, 'rb') as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        assert channel.message_encoding == 'cdr'
        assert schema.encoding == 'ros2msg'
        assert '- history: 2\n' in channel.metadata['offered_qos_profiles']
    state_schema = next(
        s for s in summary.schemas.values() if s.name == 'foothold_msgs/msg/QuadrupedState'
    ).data.decode()
    assert '\nMSG: foothold_msgs/FootState\n' in state_schema
    assert '\nMSG: builtin_interfaces/Time\n' in state_schema


def test_unfinished_bag_has_no_final_name(tmp_path: Path):
    path = tmp_path / 'run.mcap'
    writer = BagWriter(path, TOPICS).open()
    writer.write('/quadruped_state', serialize_message(make_state(0)), 0)
    assert not path.exists() and partial_path(path).exists()
    writer.finish()
    assert path.exists() and not partial_path(path).exists()
    assert writer.finish() == path  # idempotent


def test_existing_bag_is_never_overwritten(tmp_path: Path):
    path = tmp_path / 'run.mcap'
    write_bag(path, n=2)
    before = path.read_bytes()
    with pytest.raises(RecordingExistsError, match='never overwritten'):
        BagWriter(path, TOPICS).open()
    assert path.read_bytes() == before


def test_truncated_bag_is_refused_with_a_reason(tmp_path: Path):
    path = tmp_path / 'run.mcap'
    write_bag(path, n=200)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(BagFormatError, match='not a complete MCAP bag'):
        list(read_bag(path))


def test_definition_lists_each_nested_type_once():
    text = message_definition('foothold_msgs/msg/QuadrupedState')
    assert text.count('MSG: geometry_msgs/Vector3\n') == 1
    assert text.startswith('# Full state of the simulated quadruped')
