"""Decode a serialized geometry_msgs/Twist without rclpy (offline reading of bags).

The layout is that of rmw_fastrtps (XCDR1, little endian): the 4-byte encapsulation header,
then linear x, y, z and angular x, y, z as float64 (8-aligned after the header: no padding).
"""

from __future__ import annotations

import struct
from typing import NamedTuple

from foothold_msgs_py.quadruped_state_cdr import CDR_LE_HEADER

_HEADER_SIZE = len(CDR_LE_HEADER)
_TWIST = struct.Struct('<6d')


class TwistDecodeError(ValueError):
    """Bytes that are not a little-endian CDR Twist."""


class TwistView(NamedTuple):
    """A decoded Twist (m/s, rad/s)."""

    linear_x: float
    linear_y: float
    linear_z: float
    angular_x: float
    angular_y: float
    angular_z: float


def decode_twist(data: bytes) -> TwistView:
    """Unpack the serialized Twist `data` (as a raw subscription or a bag gives it)."""
    if data[:2] != CDR_LE_HEADER[:2]:
        raise TwistDecodeError(
            f'not a little-endian CDR message (encapsulation {bytes(data[:4]).hex()}, expected '
            f'{CDR_LE_HEADER.hex()}); was it written by another middleware or byte order?'
        )
    if len(data) < _HEADER_SIZE + _TWIST.size:
        raise TwistDecodeError(
            f'a Twist has {_HEADER_SIZE + _TWIST.size} bytes, got '
            f'{len(data)}: truncated or not a Twist'
        )
    return TwistView(*_TWIST.unpack_from(data, _HEADER_SIZE))
