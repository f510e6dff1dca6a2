"""The live recorder's raw-doubles path builds the recording the full decode builds."""

from __future__ import annotations

import numpy as np
from rclpy.serialization import serialize_message

from foothold_msgs.msg import QuadrupedState
from foothold_msgs_py.quadruped_state_cdr import decode_quadruped_state
from foothold_recorder.recording import RunRecorder
from foothold_recorder.run_session import add_raw_state, add_state, read_recorded_state

DATE = '2026-01-01T00:00:00.000+00:00'


def stream(n: int) -> list[bytes]:
    """Random states at 100 Hz with feet swinging (0.2 s every 0.4 s) and flickering in
    stance, one unhealthy, one repeated."""
    rng = np.random.default_rng(8)
    out = []
    for i in range(1, n + 1):
        msg = QuadrupedState()
        step = i if i != 30 else 29  # state 30 repeats the stamp of 29: not later, dropped
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(step * 10_000_000, 10**9)
        msg.sequence = i
        msg.status = QuadrupedState.STATUS_EXPLODED if i == 40 else QuadrupedState.STATUS_OK
        pose, twist = msg.body_pose, msg.body_twist
        pose.position.x, pose.position.y, pose.position.z = rng.normal(size=3)
        pose.orientation.x, pose.orientation.w = rng.normal(size=2)
        twist.linear.x, twist.angular.z = rng.normal(size=2)
        for k, (foot, foot_id) in enumerate(zip(msg.feet, ('LF', 'RF', 'LH', 'RH'))):
            foot.foot_id = foot_id
            swing = (i + 10 * k) % 40 < 20
            foot.in_contact = not swing and bool(rng.random() < 0.8)
            foot.contact_position.x, foot.foot_position.z = rng.normal(size=2)
            foot.foot_orientation.y, foot.contact_force.z = rng.normal(size=2)
            foot.contact_torque.x = float(rng.normal())
        out.append(serialize_message(msg))
    return out


def test_raw_and_decoded_states_give_equal_recordings():
    raw, decoded = RunRecorder('t', 'r', date=DATE), RunRecorder('t', 'r', date=DATE)
    for i, data in enumerate(stream(120)):
        command = (0.15, 0.0) if i > 5 else (0.0, 0.0)
        add_raw_state(raw, read_recorded_state(data), command)
        add_state(decoded, decode_quadruped_state(data), command)
    a, b = raw.finish('done'), decoded.finish('done')
    assert a == b
    assert len(a.footholds) >= 4 * 3  # one per stance: flicker does not cut them
    assert a.meta.message_drops == {'non_monotonic_time': 1, 'unhealthy_state': 1}
    assert a.footholds[3].foot_centre is not None
