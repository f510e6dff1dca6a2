"""Viewer node: the live view of a running graph, served to Foxglove (docs/viewer.md).

    foothold run foothold_recorder viewer --ros-args -p terrain_file:=terrains/terrain_000.png

then in Foxglove: Open connection -> Foxglove WebSocket -> ws://localhost:8765. It listens
on 127.0.0.1 only. It reads the state best-effort: a slow viewer never holds back the
simulator (the recorder's reliable KEEP_ALL subscription would).
"""

from __future__ import annotations

import rclpy
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from foothold_msgs_py.event_spin import spin_events
from foothold_msgs_py.input_checks import (
    RejectionLog,
    bad_start_parameter,
    start_up_parameter_errors,
)
from foothold_msgs_py.quadruped_state_cdr import StateDecodeError
from foothold_recorder.errors import FootholdRecorderError, RobotDescriptionError
from foothold_recorder.live_view import DEFAULT_PORT, LIVE_HOST, LiveView, LiveViewConfig
from foothold_recorder.recorder_viewer import load_terrain_window
from foothold_recorder.topics import (
    LATCHED_QOS,
    STATE_TOPIC,
    OccupancyGrid,
    QuadrupedState,
    String,
)
from foothold_recorder.viewer_cdr import deserialize
from foothold_recorder.viewer_messages import ROBOT_DESCRIPTION_TOPIC, SCORES_TOPIC, STRING_TYPE

SPIN_TIMEOUT_S = 0.1
# Best effort, shallow: the viewer takes what it can and drops the rest.
VIEW_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.BEST_EFFORT
)


class ViewerNode(Node):
    """Thin adapter: states, URDF and score grids in, one call into LiveView each."""

    def __init__(self) -> None:
        super().__init__('viewer')
        self.declare_parameter(
            'port',
            DEFAULT_PORT,
            ParameterDescriptor(
                description=f'TCP port of the Foxglove WebSocket server on {LIVE_HOST} '
                '(0: any free port, logged at start).',
                integer_range=[IntegerRange(from_value=0, to_value=65535)],
            ),
        )
        self.declare_parameter(
            'terrain_file',
            '',
            ParameterDescriptor(
                description='Terrain <id>.png (with its .json) the robot walks on, for the '
                '/terrain cloud; empty: no terrain shown.'
            ),
        )
        terrain_file = self.get_parameter('terrain_file').value
        try:
            terrain = (
                load_terrain_window(terrain_file, LiveViewConfig().scene) if terrain_file else None
            )
        except Exception as err:  # the terrain reader's errors: refuse to start, say why
            raise SystemExit(f'viewer: terrain_file {terrain_file}: {err}') from err
        try:
            self.view = LiveView(
                LiveViewConfig(port=int(self.get_parameter('port').value)), terrain
            )
        except FootholdRecorderError as err:
            raise SystemExit(f'viewer: {err}') from err
        self._rejections = RejectionLog(self.get_logger().warning)
        self.create_subscription(QuadrupedState, STATE_TOPIC, self._on_state, VIEW_QOS, raw=True)
        self.create_subscription(
            String, ROBOT_DESCRIPTION_TOPIC, self._on_description, LATCHED_QOS, raw=True
        )
        self.create_subscription(
            OccupancyGrid, SCORES_TOPIC, self.view.on_scores, LATCHED_QOS, raw=True
        )
        self.get_logger().info(f'live view on ws://{LIVE_HOST}:{self.view.port}')

    def _on_state(self, data: bytes) -> None:
        try:
            self.view.on_state(data)
        except StateDecodeError as err:
            self._rejections.reject('undecodable_state', str(err))

    def _on_description(self, data: bytes) -> None:
        try:
            self.view.on_robot_description(deserialize(data, STRING_TYPE).data)
        except RobotDescriptionError as err:
            self._rejections.reject('bad_robot_description', f'{err}; showing the feet only')

    def destroy_node(self) -> None:
        self.view.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    try:
        node = ViewerNode()
    except start_up_parameter_errors() as err:
        rclpy.try_shutdown()
        raise bad_start_parameter('viewer', err) from None
    executor = EventsExecutor()  # see recorder_node.main: timed slices
    executor.add_node(node)
    try:
        spin_events(executor, SPIN_TIMEOUT_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
