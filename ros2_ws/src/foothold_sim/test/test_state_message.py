"""RobotState -> serialized QuadrupedState: rclpy reads every field where the message says."""

from __future__ import annotations

import pytest
from rclpy.serialization import deserialize_message

from foothold_msgs.msg import QuadrupedState
from foothold_sim.robot_description import FOOT_IDS, JOINT_NAMES
from foothold_sim.state import FootState, HealthStatus, RobotState
from foothold_sim.state_message import to_cdr


def to_message(*args) -> QuadrupedState:
    return deserialize_message(to_cdr(*args), QuadrupedState)


def robot_state() -> RobotState:
    feet = tuple(
        FootState(
            foot_id=foot_id,
            in_contact=i != 1,
            contact_position_m=(i, 0.1 * i, 0.02),
            foot_orientation_xyzw=(0.0, 0.0, 0.0, 1.0),
            contact_force_n=(0.0, 1.0, 60.0 + i),
            contact_torque_nm=(0.0, 0.0, 0.1 * i),
            foot_position_m=(i, 0.1 * i - 0.01, 0.045),
        )
        for i, foot_id in enumerate(FOOT_IDS)
    )
    return RobotState(
        time_s=12.3456,
        base_position_m=(1.0, 2.0, 0.45),
        base_orientation_xyzw=(0.0, 0.0, 0.3826834, 0.9238795),
        base_linear_velocity_mps=(0.04, 0.0, 0.0),
        base_angular_velocity_radps=(0.0, 0.0, 0.01),
        joint_names=JOINT_NAMES,
        joint_positions_rad=tuple(range(12)),
        joint_velocities_radps=(0.5,) * 12,
        joint_torques_nm=(-2.0,) * 12,
        feet=feet,
    )


def test_fields_are_copied_and_stamped_with_sim_time():
    msg = to_message(robot_state(), 42)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345600000)
    assert msg.header.frame_id == 'world' and msg.sequence == 42
    assert msg.status == HealthStatus.OK == msg.STATUS_OK
    assert (msg.body_pose.position.x, msg.body_pose.position.z) == (1.0, 0.45)
    assert msg.body_pose.orientation.z == 0.3826834
    assert msg.body_twist.linear.x == 0.04 and msg.body_twist.angular.z == 0.01
    assert list(msg.joint_names) == list(JOINT_NAMES)
    assert list(msg.joint_positions) == list(map(float, range(12)))
    assert list(msg.joint_efforts) == [-2.0] * 12
    assert [foot.foot_id for foot in msg.feet] == list(FOOT_IDS)
    assert [foot.in_contact for foot in msg.feet] == [True, False, True, True]
    assert msg.feet[3].contact_force.z == 63.0 and msg.feet[2].contact_position.y == 0.2
    assert [foot.foot_position.z for foot in msg.feet] == [0.045] * 4
    assert msg.feet[2].foot_position.y == pytest.approx(0.19)


def test_unhealthy_states_carry_their_flag_and_reason():
    msg = to_message(robot_state(), 1, HealthStatus.BELOW_TERRAIN, 'foot LF 3 cm below')
    assert msg.status == msg.STATUS_BELOW_TERRAIN
    assert msg.status_message == 'foot LF 3 cm below'
