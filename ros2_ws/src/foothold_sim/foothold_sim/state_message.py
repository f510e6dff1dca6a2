"""RobotState (plain Python) to foothold_msgs/QuadrupedState, one field at a time."""

from __future__ import annotations

from foothold_msgs.msg import QuadrupedState
from foothold_sim.state import HealthStatus, RobotState

WORLD_FRAME = 'world'


def to_message(state: RobotState, sequence: int, status: HealthStatus = HealthStatus.OK,
               status_message: str = '') -> QuadrupedState:
    """Build the QuadrupedState of `state`, stamped with its sim time."""
    msg = QuadrupedState()
    msg.header.frame_id = WORLD_FRAME
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(round(state.time_s * 1e9),
                                                            1_000_000_000)
    msg.sequence = sequence
    msg.status = int(status)
    msg.status_message = status_message
    pose, twist = msg.body_pose, msg.body_twist
    pose.position.x, pose.position.y, pose.position.z = state.base_position_m
    (pose.orientation.x, pose.orientation.y, pose.orientation.z,
     pose.orientation.w) = state.base_orientation_xyzw
    twist.linear.x, twist.linear.y, twist.linear.z = state.base_linear_velocity_mps
    twist.angular.x, twist.angular.y, twist.angular.z = state.base_angular_velocity_radps
    msg.joint_names = list(state.joint_names)
    msg.joint_positions = list(state.joint_positions_rad)
    msg.joint_velocities = list(state.joint_velocities_radps)
    msg.joint_efforts = list(state.joint_torques_nm)
    for out, foot in zip(msg.feet, state.feet):
        out.foot_id = foot.foot_id
        out.in_contact = foot.in_contact
        p, q = out.contact_position, out.foot_orientation
        p.x, p.y, p.z = foot.contact_position_m
        q.x, q.y, q.z, q.w = foot.foot_orientation_xyzw
        f, t = out.contact_force, out.contact_torque
        f.x, f.y, f.z = foot.contact_force_n
        t.x, t.y, t.z = foot.contact_torque_nm
    return msg
