"""The topics a run records, their types and QoS: one place for the recorder and the player."""

from __future__ import annotations

from geometry_msgs.msg import Twist
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from foothold_msgs.msg import QuadrupedState
from foothold_recorder.bag import TopicInfo

__all__ = ['CMD_VEL_TOPIC', 'QuadrupedState', 'RECORDED_TOPICS', 'RECORDING_QOS',
           'STATE_TOPIC', 'Twist']

STATE_TOPIC = '/quadruped_state'
CMD_VEL_TOPIC = '/cmd_vel'
# Reliable KEEP_ALL on both ends gives back-pressure: a publisher faster than the recorder
# is slowed down instead of losing messages (a reliable KEEP_LAST writer silently overwrites
# what a slow reader has not taken, see PLATFORM_NOTES). Sequence numbers still count loss.
RECORDING_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                           reliability=ReliabilityPolicy.RELIABLE)

RECORDED_TOPICS = {
    STATE_TOPIC: TopicInfo(STATE_TOPIC, 'foothold_msgs/msg/QuadrupedState',
),
    CMD_VEL_TOPIC: TopicInfo(CMD_VEL_TOPIC, 'geometry_msgs/msg/Twist'),
}
MESSAGE_TYPES = {STATE_TOPIC: QuadrupedState, CMD_VEL_TOPIC: Twist}
