"""The ROS side of the recorded topics: message classes and QoS (names: topic_names.py)."""

from __future__ import annotations

from geometry_msgs.msg import Twist
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from foothold_msgs.msg import QuadrupedState, SwingTarget
from foothold_recorder.topic_names import (
    CMD_VEL_TOPIC,
    RECORDED_TOPICS,
    STATE_TOPIC,
    SWING_TARGET_TOPIC,
)

__all__ = [
    'CMD_VEL_TOPIC',
    'QuadrupedState',
    'RECORDED_TOPICS',
    'RECORDING_QOS',
    'STATE_TOPIC',
    'SWING_TARGET_TOPIC',
    'SwingTarget',
    'Twist',
]

# Reliable KEEP_ALL on both ends gives back-pressure: a publisher faster than the recorder
# is slowed down instead of losing messages (a reliable KEEP_LAST writer silently overwrites
# what a slow reader has not taken, see PLATFORM_NOTES). Sequence numbers still count loss.
RECORDING_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
