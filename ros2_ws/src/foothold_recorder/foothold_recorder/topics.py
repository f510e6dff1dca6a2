"""The ROS side of the recorded topics: message classes and QoS (names: topic_names.py)."""

from __future__ import annotations

from geometry_msgs.msg import Twist
from nav_msgs.msg import OccupancyGrid
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from foothold_msgs.msg import QuadrupedState, SwingTarget
from foothold_recorder.topic_names import (
    CMD_VEL_TOPIC,
    RECORDED_TOPICS,
    STATE_TOPIC,
    SWING_TARGET_TOPIC,
)

__all__ = [
    'CMD_VEL_TOPIC',
    'LATCHED_QOS',
    'OccupancyGrid',
    'QuadrupedState',
    'RECORDED_TOPICS',
    'RECORDING_QOS',
    'STATE_TOPIC',
    'SWING_TARGET_TOPIC',
    'SwingTarget',
    'String',
    'Twist',
]

# Reliable KEEP_ALL on both ends gives back-pressure: a publisher faster than the recorder
# is slowed down instead of losing messages (a reliable KEEP_LAST writer silently overwrites
# what a slow reader has not taken, see PLATFORM_NOTES). Sequence numbers still count loss.
RECORDING_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
# The robot description and the score grid are latched by their publishers (transient local,
# depth 1): a recorder started later still gets the last one.
LATCHED_QOS = QoSProfile(
    depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE
)
