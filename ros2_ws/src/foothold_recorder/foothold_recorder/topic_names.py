"""The topics a run records and their type names, without ROS (offline readers use these)."""

from __future__ import annotations

from foothold_recorder.bag import TopicInfo

STATE_TOPIC = '/quadruped_state'
CMD_VEL_TOPIC = '/cmd_vel'
# Each swing's nominal and commanded foothold (foothold_msgs/SwingTarget); in the JSON
# recording (nominal_target, commanded_target), not in the bag.
SWING_TARGET_TOPIC = '/swing_target'
RECORDED_TOPICS = {
    STATE_TOPIC: TopicInfo(STATE_TOPIC, 'foothold_msgs/msg/QuadrupedState'),
    CMD_VEL_TOPIC: TopicInfo(CMD_VEL_TOPIC, 'geometry_msgs/msg/Twist'),
}
