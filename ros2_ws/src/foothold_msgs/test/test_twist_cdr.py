"""The rclpy-free Twist decode agrees with rclpy's serializer."""

from __future__ import annotations

import pytest
from geometry_msgs.msg import Twist
from rclpy.serialization import serialize_message

from foothold_msgs_py.twist_cdr import TwistDecodeError, TwistView, decode_twist


def test_decode_matches_rclpy() -> None:
    msg = Twist()
    msg.linear.x, msg.linear.y, msg.linear.z = 0.25, -0.5, 1e-9
    msg.angular.x, msg.angular.y, msg.angular.z = -3.0, 7.5, float('inf')
    assert decode_twist(serialize_message(msg)) == TwistView(
        0.25, -0.5, 1e-9, -3.0, 7.5, float('inf')
    )


def test_truncated_and_foreign_bytes_are_refused() -> None:
    data = serialize_message(Twist())
    with pytest.raises(TwistDecodeError, match='truncated'):
        decode_twist(data[:-1])
    with pytest.raises(TwistDecodeError, match='little-endian'):
        decode_twist(b'\x00\x00' + data[2:])
