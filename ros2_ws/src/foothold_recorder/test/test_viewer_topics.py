"""Viewer topics of a recorded run, read back by the independent rosbags reader."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from synthetic_states import crawl_states

from foothold_recorder.precision import rounded
from foothold_recorder.recording import read_recording
from foothold_recorder.run_session import RecorderConfig, RecorderSession
from foothold_recorder.urdf_tree import UrdfTree, compose
from foothold_recorder.viewer_cdr import serialize
from foothold_recorder.viewer_messages import (
    GRID_TYPE,
    STRING_TYPE,
    foothold_marker_layout,
    joint_state_layout,
    msg_type,
    robot_description_cdr,
    tf_layout,
)
from foothold_recorder.viewer_topics import HEAVY_RGBA, UNKNOWN_RGBA, foothold_slip_m, slip_rgba
from foothold_sim.robot_description import robot_urdf
from foothold_sim.terrain import TerrainConfig, generate_terrain, load_terrain, save_terrain

VIEWER = ('/tf', '/joint_states', '/robot_description', '/footholds', '/terrain')


def crawl_state_bytes(n_cycles: int) -> list[bytes]:
    """Serialized once: rclpy leaves CDR pad bytes uninitialised, so two serializations of
    one message may differ in them."""
    return [serialize_message(state) for state in crawl_states(n_cycles=n_cycles)]


CRAWL = crawl_state_bytes(n_cycles=4)


def _random_values(layout, rng: np.random.Generator) -> list:
    ints = {'i': (-(2**31), 2**31), 'I': (0, 2**32)}
    return [
        int(rng.integers(*ints[code])) if code in ints else float(np.float32(rng.normal()))
        for code in layout.codes
    ]


@pytest.mark.parametrize(
    'layout',
    [
        tf_layout((('world', 'base'), ('base', 'LF_HIP'), ('LF_HIP', 'LF_THIGH'))),
        joint_state_layout(('a', 'bb', 'ccc'), (3, 3, 0)),
        foothold_marker_layout(0.04),
    ],
    ids=['tf', 'joint_states', 'marker'],
)
def test_fast_layouts_give_the_bytes_of_the_rosbags_serializer(layout):
    rng = np.random.default_rng(4)
    for _ in range(20):
        values = _random_values(layout, rng)
        assert layout.pack(values) == layout.reference(values)


def test_urdf_tree_composes_rpy_origins_and_prismatic_joints():
    urdf = """<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
      <joint name="turn" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/><axis xyz="0 0 1"/></joint>
      <joint name="slide" type="prismatic"><parent link="b"/><child link="c"/>
        <origin xyz="0 0 0"/><axis xyz="1 0 0"/></joint></robot>"""
    tree = UrdfTree(urdf)
    poses = dict(zip(tree.edges, tree.poses({'turn': math.pi / 2, 'slide': 2.0})))
    # b is turned by pi/2 (origin) + pi/2 (joint) = pi about z: c's +x slide points to -x.
    c_in_a = compose(poses[('a', 'b')], poses[('b', 'c')])
    np.testing.assert_allclose(c_in_a[0], (-1.0, 0.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(np.abs(c_in_a[1]), (0.0, 0.0, 1.0, 0.0), atol=1e-12)


def _record(tmp_path: Path, viewer_topics: bool = True, urdf: str | None = None, grid=None):
    terrain_png = save_terrain(
        generate_terrain(TerrainConfig(size_px=257), seed=3), tmp_path / 'terrains'
    )
    session = RecorderSession(
        RecorderConfig(
            tmp_path / 'out',
            terrain_dir=terrain_png.parent,
            viewer_topics=viewer_topics,
            bag_states=True,  # the states beside the viewer topics they are made from
        )
    )
    if urdf is not None:
        assert session.on_robot_description(robot_description_cdr(urdf)) is None
    session.start(terrain_png.stem)
    for i, data in enumerate(CRAWL):
        session.on_state(data)
        if grid is not None and i == 100:
            session.on_scores(grid)
    result = session.stop('test')
    json_path, bag = result.paths
    return read_recording(json_path), bag, terrain_png, session


def _messages(bag: Path) -> dict[str, list]:
    out: dict[str, list] = {}
    with AnyReader([bag]) as reader:
        for connection, log_ns, raw in reader.messages():
            message = reader.deserialize(raw, connection.msgtype)
            out.setdefault(connection.topic, []).append((log_ns, message, raw))
        out['_qos'] = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    return out


def test_viewer_topics_round_trip_through_rosbags(tmp_path: Path):
    urdf = robot_urdf()
    recording, bag, terrain_png, _ = _record(tmp_path, urdf=urdf)
    messages = _messages(bag)
    assert set(VIEWER) <= set(messages)
    states = {log: m for log, m, _ in messages['/quadruped_state']}

    ((_, description, _),) = messages['/robot_description']
    assert description.data == urdf
    ElementTree.fromstring(description.data)  # the URDF parses
    (qos,) = messages['_qos']['/robot_description']
    assert qos.durability.name == 'TRANSIENT_LOCAL' and qos.depth == 1

    # /tf at 10 Hz of sim time from 100 Hz states; world -> base is the state's pose, at the
    # float32 precision of the bag's viewer values.
    tf = messages['/tf']
    assert abs(len(tf) - len(states) / 10) <= 1
    tree = UrdfTree(urdf)
    for log_ns, message, _ in tf:
        first = message.transforms[0]
        state = states[log_ns]
        assert (first.header.frame_id, first.child_frame_id) == ('world', tree.root_link)
        pose = state.body_pose.position
        got = first.transform.translation
        assert (got.x, got.y, got.z) == tuple(rounded([pose.x, pose.y, pose.z]))
        frames = {t.child_frame_id: t.header.frame_id for t in message.transforms}
        for foot in ('LF', 'RF', 'LH', 'RH'):  # each foot chains to world
            frame, hops = f'{foot}_FOOT', 0
            while frame != 'world' and hops < 10:
                frame, hops = frames[frame], hops + 1
            assert frame == 'world'
    joint_states = messages['/joint_states']
    assert len(joint_states) == len(tf)
    log_ns, joints, _ = joint_states[-1]
    assert list(joints.name) == list(states[log_ns].joint_names)
    np.testing.assert_array_equal(joints.position, rounded(states[log_ns].joint_positions))
    assert joints.position.astype(np.float32).astype(np.float64).tolist() == list(joints.position)

    # One sphere per foothold: the last message of each id is its final colour.
    markers = {}
    for _, message, _ in messages['/footholds']:
        for marker in message.markers:
            markers[marker.id] = marker
    assert sorted(markers) == [f.index for f in recording.footholds]
    for foothold in recording.footholds:
        marker = markers[foothold.index]
        position = marker.pose.position
        # the marker has the message's float64, the JSON the float32 it keeps (format 4)
        assert tuple(rounded([position.x, position.y, position.z])) == tuple(
            foothold.foot_position[0]
        )
        expected = (
            slip_rgba(foothold_slip_m(foothold)) if foothold.liftoff_observed else UNKNOWN_RGBA
        )
        colour = (marker.color.r, marker.color.g, marker.color.b, marker.color.a)
        np.testing.assert_allclose(colour, expected, rtol=1e-6)

    # The terrain window: points on the terrain's own heights, bounded in size.
    terrain = load_terrain(terrain_png)
    for _, cloud, _ in messages['/terrain']:
        points = np.frombuffer(cloud.data, dtype='<f4').reshape(-1, 3)
        assert 0 < len(points) <= 81 * 81 and cloud.header.frame_id == 'world'
        row, col = terrain.world_to_pixel(points[:, 0], points[:, 1])
        np.testing.assert_allclose(row, np.round(row), atol=1e-3)
        heights = terrain.heights_m[np.round(row).astype(int), np.round(col).astype(int)]
        np.testing.assert_array_equal(points[:, 2], heights)


def test_slip_colours_follow_the_heavy_slip_boundary():
    assert slip_rgba(0.0)[:3] == (0.0, 0.8, 0.1)
    assert slip_rgba(0.0201) == HEAVY_RGBA
    assert slip_rgba(0.02) != HEAVY_RGBA  # little slip <= 2 cm (thesis 4.1)
    assert slip_rgba(math.nan) == UNKNOWN_RGBA


def test_the_state_stream_and_the_json_are_the_same_with_viewer_topics_off(tmp_path: Path):
    with_viewer, bag_on, _, _ = _record(tmp_path / 'on', urdf=robot_urdf())
    without, bag_off, _, _ = _record(tmp_path / 'off', viewer_topics=False, urdf=robot_urdf())
    on, off = _messages(bag_on), _messages(bag_off)
    assert set(off) - {'_qos'} == {'/quadruped_state'}  # no cmd_vel sent, no viewer topic
    assert [raw for _, _, raw in on['/quadruped_state']] == [
        raw for _, _, raw in off['/quadruped_state']
    ]
    assert with_viewer.footholds == without.footholds
    assert with_viewer.global_track == without.global_track


def test_the_score_grid_is_passed_through_unchanged(tmp_path: Path):
    grid = msg_type(GRID_TYPE)(
        header=msg_type('std_msgs/msg/Header')(
            stamp=msg_type('builtin_interfaces/msg/Time')(sec=1, nanosec=0), frame_id='world'
        ),
        info=msg_type('nav_msgs/msg/MapMetaData')(
            map_load_time=msg_type('builtin_interfaces/msg/Time')(sec=0, nanosec=0),
            resolution=0.02,
            width=3,
            height=2,
            origin=msg_type('geometry_msgs/msg/Pose')(
                position=msg_type('geometry_msgs/msg/Point')(x=0.5, y=-0.5, z=0.0),
                orientation=msg_type('geometry_msgs/msg/Quaternion')(x=0.0, y=0.0, z=0.0, w=1.0),
            ),
        ),
        data=np.array([0, 10, 20, 30, 40, -1], dtype=np.int8),
    )
    data = serialize(grid, GRID_TYPE)
    _, bag, _, _ = _record(tmp_path, urdf=robot_urdf(), grid=data)
    ((_, decoded, raw),) = _messages(bag)['/foothold_scores']
    assert raw == data and list(decoded.data) == [0, 10, 20, 30, 40, -1]


def test_a_bad_robot_description_leaves_the_feet_on_tf(tmp_path: Path):
    terrain_png = save_terrain(
        generate_terrain(TerrainConfig(size_px=257), seed=3), tmp_path / 'terrains'
    )
    session = RecorderSession(RecorderConfig(tmp_path / 'out', terrain_dir=terrain_png.parent))
    session.on_robot_description(serialize(msg_type(STRING_TYPE)(data='<robot'), STRING_TYPE))
    session.start(terrain_png.stem)
    assert any('not XML' in problem for problem in session.viewer.problems)
    for data in crawl_state_bytes(n_cycles=1):
        session.on_state(data)
    _, bag = session.stop('test').paths
    messages = _messages(bag)
    assert '/robot_description' not in messages
    frames = {t.child_frame_id: t.header.frame_id for t in messages['/tf'][-1][1].transforms}
    assert frames == {'base': 'world', **{f'{f}_FOOT': 'base' for f in ('LF', 'RF', 'LH', 'RH')}}
