"""The viewer topics' messages as rosbags objects, and the fast layouts of the frequent ones.

Frames: `world` (the terrain centre, the state's frame), the URDF's links below it (`base`
first). Types are the ROS 2 Jazzy ones Foxglove and RViz render.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache
from typing import Any

import numpy as np

from foothold_recorder.bag import TopicInfo
from foothold_recorder.viewer_cdr import CdrLayout, message_definition, msg_type, serialize

WORLD_FRAME = 'world'
TF_TOPIC = '/tf'
JOINT_STATES_TOPIC = '/joint_states'
ROBOT_DESCRIPTION_TOPIC = '/robot_description'
FOOTHOLDS_TOPIC = '/footholds'
TERRAIN_TOPIC = '/terrain'
SCORES_TOPIC = '/foothold_scores'  # what the scorer node publishes (foothold_learning)
TF_TYPE = 'tf2_msgs/msg/TFMessage'
JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
STRING_TYPE = 'std_msgs/msg/String'
MARKER_ARRAY_TYPE = 'visualization_msgs/msg/MarkerArray'
CLOUD_TYPE = 'sensor_msgs/msg/PointCloud2'
GRID_TYPE = 'nav_msgs/msg/OccupancyGrid'
FOOTHOLD_NAMESPACE = 'footholds'
# QoS as the publishers that usually own these topics offer them: robot_state_publisher
# latches /robot_description (transient local, depth 1); tf2 uses depth 100.
VIEWER_TOPICS = {
    TF_TOPIC: TopicInfo(TF_TOPIC, TF_TYPE, depth=100),
    JOINT_STATES_TOPIC: TopicInfo(JOINT_STATES_TOPIC, JOINT_STATE_TYPE, depth=10),
    ROBOT_DESCRIPTION_TOPIC: TopicInfo(
        ROBOT_DESCRIPTION_TOPIC, STRING_TYPE, depth=1, transient_local=True
    ),
    FOOTHOLDS_TOPIC: TopicInfo(FOOTHOLDS_TOPIC, MARKER_ARRAY_TYPE, depth=100),
    TERRAIN_TOPIC: TopicInfo(TERRAIN_TOPIC, CLOUD_TYPE, depth=1),
    SCORES_TOPIC: TopicInfo(SCORES_TOPIC, GRID_TYPE, depth=1, transient_local=True),
}


def viewer_topics() -> dict[str, TopicInfo]:
    """The viewer topics with the schema text each is written with."""
    return {
        name: TopicInfo(
            info.name,
            info.type_name,
            info.reliable,
            info.depth,
            info.transient_local,
            message_definition(info.type_name),
        )
        for name, info in VIEWER_TOPICS.items()
    }


def _t(name: str) -> Any:
    return msg_type(name)


def _header(sec: int, nanosec: int, frame_id: str) -> Any:
    stamp = _t('builtin_interfaces/msg/Time')(sec=sec, nanosec=nanosec)
    return _t('std_msgs/msg/Header')(stamp=stamp, frame_id=frame_id)


@cache  # one layout per shape and process: building one serializes once
def tf_layout(edges: tuple[tuple[str, str], ...]) -> CdrLayout:
    """TFMessage of one transform per (parent, child); values per transform: sec, nanosec,
    translation x, y, z, rotation x, y, z, w."""
    transform_stamped = _t('geometry_msgs/msg/TransformStamped')
    transform = _t('geometry_msgs/msg/Transform')
    vector, quaternion = _t('geometry_msgs/msg/Vector3'), _t('geometry_msgs/msg/Quaternion')

    def build(v: Sequence[Any]) -> Any:
        transforms = []
        for i, (parent, child) in enumerate(edges):
            s, n, tx, ty, tz, qx, qy, qz, qw = v[9 * i : 9 * i + 9]
            transforms.append(
                transform_stamped(
                    header=_header(s, n, parent),
                    child_frame_id=child,
                    transform=transform(
                        translation=vector(x=tx, y=ty, z=tz),
                        rotation=quaternion(x=qx, y=qy, z=qz, w=qw),
                    ),
                )
            )
        return _t(TF_TYPE)(transforms=transforms)

    return CdrLayout(TF_TYPE, build, ('i', 'I', *'d' * 7) * len(edges))


@cache  # one layout per shape and process: building one serializes once
def joint_state_layout(names: tuple[str, ...], lengths: tuple[int, ...]) -> CdrLayout:
    """JointState of fixed joint names and array `lengths` (position, velocity, effort);
    values: sec, nanosec, then the positions, velocities and efforts."""
    bounds = np.cumsum([2, *lengths])

    def build(v: Sequence[Any]) -> Any:
        arrays = [np.array(v[a:b], dtype=np.float64) for a, b in zip(bounds[:-1], bounds[1:])]
        return _t(JOINT_STATE_TYPE)(
            header=_header(v[0], v[1], ''), name=list(names), position=arrays[0],
            velocity=arrays[1], effort=arrays[2],
        )  # fmt: skip

    return CdrLayout(JOINT_STATE_TYPE, build, ('i', 'I', *'d' * int(sum(lengths))))


@cache  # one layout per shape and process: building one serializes once
def foothold_marker_layout(diameter_m: float) -> CdrLayout:
    """MarkerArray of one sphere in `world`; values: sec, nanosec, id, x, y, z, r, g, b, a."""
    marker = _t('visualization_msgs/msg/Marker')
    point, vector = _t('geometry_msgs/msg/Point'), _t('geometry_msgs/msg/Vector3')

    def build(v: Sequence[Any]) -> Any:
        sec, nanosec, marker_id, x, y, z, r, g, b, a = v
        sphere = marker(
            header=_header(sec, nanosec, WORLD_FRAME),
            ns=FOOTHOLD_NAMESPACE,
            id=marker_id,
            type=marker.SPHERE,
            action=marker.ADD,
            pose=_t('geometry_msgs/msg/Pose')(
                position=point(x=x, y=y, z=z),
                orientation=_t('geometry_msgs/msg/Quaternion')(x=0.0, y=0.0, z=0.0, w=1.0),
            ),
            scale=vector(x=diameter_m, y=diameter_m, z=diameter_m),
            color=_t('std_msgs/msg/ColorRGBA')(r=r, g=g, b=b, a=a),
            lifetime=_t('builtin_interfaces/msg/Duration')(sec=0, nanosec=0),  # forever
            frame_locked=False,
            points=[],
            colors=[],
            texture_resource='',
            texture=_t('sensor_msgs/msg/CompressedImage')(
                header=_header(0, 0, ''), format='', data=np.zeros(0, dtype=np.uint8)
            ),
            uv_coordinates=[],
            text='',
            mesh_resource='',
            mesh_file=_t('visualization_msgs/msg/MeshFile')(
                filename='', data=np.zeros(0, dtype=np.uint8)
            ),
            mesh_use_embedded_materials=False,
        )
        return _t(MARKER_ARRAY_TYPE)(markers=[sphere])

    return CdrLayout(MARKER_ARRAY_TYPE, build, ('i', 'I', 'i', *'ddd', *'ffff'))


def robot_description_cdr(urdf_text: str) -> bytes:
    """std_msgs/String of the URDF."""
    return serialize(_t(STRING_TYPE)(data=urdf_text), STRING_TYPE)


def point_cloud_cdr(sec: int, nanosec: int, points_xyz: np.ndarray) -> bytes:
    """PointCloud2 in `world` of (N, 3) points: fields x, y, z float32, one row, dense."""
    field = _t('sensor_msgs/msg/PointField')
    points = np.ascontiguousarray(points_xyz, dtype='<f4')
    fields = [
        field(name=name, offset=4 * i, datatype=field.FLOAT32, count=1)
        for i, name in enumerate('xyz')
    ]
    message = _t(CLOUD_TYPE)(
        header=_header(sec, nanosec, WORLD_FRAME),
        height=1,
        width=points.shape[0],
        fields=fields,
        is_bigendian=False,
        point_step=12,
        row_step=12 * points.shape[0],
        data=points.reshape(-1).view(np.uint8),
        is_dense=True,
    )
    return serialize(message, CLOUD_TYPE)
