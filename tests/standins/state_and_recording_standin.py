"""A stand-in node for the harness test: publishes QuadrupedState, answers StartRecording."""

from __future__ import annotations

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from foothold_msgs.msg import QuadrupedState
from foothold_msgs.srv import StartRecording

FOOT_IDS = ('LF', 'RF', 'LH', 'RH')


class StandinNode(Node):
    """Publishes a fixed, recognisable state at 20 Hz and accepts recordings."""

    def __init__(self) -> None:
        super().__init__('standin')
        self._publisher = self.create_publisher(QuadrupedState, 'quadruped_state', 10)
        self.create_service(StartRecording, 'start_recording', self._start_recording)
        self.create_timer(0.05, self._publish)
        self._count = 0

    def _publish(self) -> None:
        msg = QuadrupedState()
        msg.header.frame_id = 'world'
        msg.body_pose.position.x = 1.5
        msg.joint_names = [
            f'{foot}_{joint}' for foot in FOOT_IDS for joint in ('HAA', 'HFE', 'KFE')
        ]
        msg.joint_positions = [0.1 * i for i in range(12)]
        for foot, foot_id in zip(msg.feet, FOOT_IDS):
            foot.foot_id = foot_id
            foot.in_contact = foot_id != 'RF'
        self._publisher.publish(msg)

    def _start_recording(self, request, response):
        self._count += 1
        response.success = True
        response.recording_id = f'{request.terrain_id}_{self._count:04d}'
        response.message = 'started'
        return response


def main() -> None:
    rclpy.init()
    node = StandinNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
