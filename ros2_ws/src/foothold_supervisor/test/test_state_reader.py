"""The supervisor's fixed-offset read of a state gives the sample the full decode gives."""

from __future__ import annotations

import numpy as np
from rclpy.serialization import serialize_message

from foothold_msgs.msg import QuadrupedState
from foothold_msgs_py.quadruped_state_cdr import decode_quadruped_state
from foothold_supervisor.deviation import StateSample
from foothold_supervisor.state_reader import STATUS_OK, read_judged_state


def decoded_sample(data: bytes, origin_ns: int) -> StateSample:
    """The monitor's sample as the supervisor made it from a full decode before."""
    msg = decode_quadruped_state(data)
    return StateSample(
        stamp_s=(msg.stamp_ns - origin_ns) * 1e-9,
        status_ok=msg.status == QuadrupedState.STATUS_OK,
        x_m=msg.position[0],
        y_m=msg.position[1],
        orientation_xyzw=msg.orientation,
        feet_in_contact=tuple(foot.in_contact for foot in msg.feet),
        feet_xy_m=tuple(foot.contact_position[:2] for foot in msg.feet),
    )


def test_sample_and_stamp_equal_the_full_decode():
    assert STATUS_OK == QuadrupedState.STATUS_OK
    rng = np.random.default_rng(2)
    for i in range(20):
        msg = QuadrupedState()
        msg.header.stamp.sec, msg.header.stamp.nanosec = 100 + i, int(rng.integers(0, 10**9))
        msg.status = int(i % 3 == 0) * QuadrupedState.STATUS_EXPLODED
        msg.status_message = 'exploded' if msg.status else ''
        msg.body_pose.position.x, msg.body_pose.position.y = rng.normal(size=2)
        msg.body_pose.orientation.x, msg.body_pose.orientation.w = rng.normal(size=2)
        msg.joint_names = ['a'] * (i % 4)
        msg.joint_positions = msg.joint_velocities = msg.joint_efforts = [0.5] * (i % 4)
        for foot, foot_id in zip(msg.feet, ('LF', 'RF', 'LH', 'RH')):
            foot.foot_id = foot_id
            foot.in_contact = bool(rng.integers(2))
            foot.contact_position.x, foot.contact_position.y = rng.normal(size=2)
        data = serialize_message(msg)
        origin_ns = 99_123_456_789
        judged = read_judged_state(data)
        assert judged.sample(origin_ns) == decoded_sample(data, origin_ns)
        assert judged.stamp_s == decode_quadruped_state(data).stamp_s
