"""QuadrupedState to and from its CDR bytes without rclpy message objects.

The state streams at 100 Hz of sim time, several times real time, into three processes. A
`foothold_msgs.msg.QuadrupedState` is about 60 Python objects, and building, publishing or
deserializing one costs 100-200 us; these functions pack and unpack the same bytes with
`struct` in 5-15 us. The layout is that of rmw_fastrtps (XCDR1, little endian): every
primitive is aligned to its size, counted from the end of the 4-byte encapsulation header.
Tests check both directions against rclpy's serialize_message/deserialize_message.
"""

from __future__ import annotations

import functools
import struct
from typing import NamedTuple

CDR_LE_HEADER = b'\x00\x01\x00\x00'  # encapsulation: plain CDR, little endian, no options
_HEADER_SIZE = len(CDR_LE_HEADER)

_U32 = struct.Struct('<I')
_STAMP = struct.Struct('<iI')  # builtin_interfaces/Time: int32 sec, uint32 nanosec
_SEQUENCE_STATUS = struct.Struct('<QB')  # uint64 sequence, uint8 status
_BODY = struct.Struct('<13d')  # Pose (position 3, orientation 4) + Twist (linear 3, angular 3)
# contact_position 3, foot_position 3, foot_orientation 4, contact_force 3, contact_torque 3
_FOOT_VECTORS = struct.Struct('<16d')
# FootState before foot_position existed (bags of format 1): the same without foot_position.
_FOOT_VECTORS_V1 = struct.Struct('<13d')
ABSENT_POSITION = (float('nan'),) * 3  # foot_position of a state that did not carry one
_FEET = 4  # FootState[4] feet: a fixed-size array, no count on the wire


class FootView(NamedTuple):
    """One foothold_msgs/FootState as plain tuples (world frame, SI units)."""

    foot_id: str
    in_contact: bool
    contact_position: tuple[float, float, float]
    foot_position: tuple[float, float, float]  # centre of the ball foot, always set
    foot_orientation: tuple[float, float, float, float]  # x, y, z, w
    contact_force: tuple[float, float, float]
    contact_torque: tuple[float, float, float]


class StateView(NamedTuple):
    """One foothold_msgs/QuadrupedState as plain tuples (world frame, SI units)."""

    stamp_sec: int
    stamp_nanosec: int
    frame_id: str
    sequence: int
    status: int
    status_message: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]  # x, y, z, w
    linear_velocity: tuple[float, float, float]
    angular_velocity: tuple[float, float, float]
    joint_names: tuple[str, ...]
    joint_positions: tuple[float, ...]
    joint_velocities: tuple[float, ...]
    joint_efforts: tuple[float, ...]
    feet: tuple[FootView, ...]

    @property
    def stamp_ns(self) -> int:
        """Header stamp in nanoseconds."""
        return self.stamp_sec * 1_000_000_000 + self.stamp_nanosec

    @property
    def stamp_s(self) -> float:
        """Header stamp in seconds."""
        return self.stamp_sec + self.stamp_nanosec * 1e-9


class StateDecodeError(ValueError):
    """The bytes are not a little-endian CDR QuadrupedState."""


# --- decoding ------------------------------------------------------------------------------


def decode_quadruped_state(data: bytes, with_foot_position: bool = True) -> StateView:
    """Unpack the serialized QuadrupedState `data` (as a raw subscription or a bag gives it).

    with_foot_position=False reads the older FootState without foot_position (bags recorded
    before it existed); foot_position is then ABSENT_POSITION (NaN).
    """
    if data[:2] != CDR_LE_HEADER[:2]:
        raise StateDecodeError(
            f'not a little-endian CDR message (encapsulation {bytes(data[:4]).hex()}, expected '
            f'{CDR_LE_HEADER.hex()}); was it written by another middleware or byte order?'
        )
    try:
        if with_foot_position:
            view = _decode_known_shape(data)
            if view is not None:
                return view
        view = _decode(data, with_foot_position)
        if with_foot_position:
            _learn_shape(data, view)
        return view
    except (struct.error, IndexError, UnicodeDecodeError) as err:
        raise StateDecodeError(
            f'QuadrupedState of {len(data)} bytes is truncated or corrupt: {err}'
        ) from err


def _decode(b: bytes, with_foot_position: bool) -> StateView:
    sec, nanosec = _STAMP.unpack_from(b, 4)
    frame_id, o = _string(b, 12)
    o = _align(o, 8)
    sequence, status = _SEQUENCE_STATUS.unpack_from(b, o)
    status_message, o = _string(b, _align(o + 9, 4))
    o = _align(o, 8)
    body = _BODY.unpack_from(b, o)
    o += _BODY.size
    (count,) = _U32.unpack_from(b, o)
    o += 4
    names = []
    for _ in range(count):
        name, o = _string(b, _align(o, 4))
        names.append(name)
    arrays = []
    for _ in range(3):  # joint_positions, joint_velocities, joint_efforts
        values, o = _doubles(b, _align(o, 4))
        arrays.append(values)
    feet = []
    for _ in range(_FEET):
        foot_id, o = _string(b, _align(o, 4))
        in_contact = b[o] != 0
        o = _align(o + 1, 8)
        if with_foot_position:
            v = _FOOT_VECTORS.unpack_from(b, o)
            o += _FOOT_VECTORS.size
            feet.append(FootView(foot_id, in_contact, v[0:3], v[3:6], v[6:10], v[10:13], v[13:16]))
        else:
            v = _FOOT_VECTORS_V1.unpack_from(b, o)
            o += _FOOT_VECTORS_V1.size
            feet.append(
                FootView(foot_id, in_contact, v[0:3], ABSENT_POSITION, v[3:7], v[7:10], v[10:13])
            )
    return StateView(
        sec,
        nanosec,
        frame_id,
        sequence,
        status,
        status_message,
        body[0:3],
        body[3:7],
        body[7:10],
        body[10:13],
        tuple(names),
        *arrays,
        tuple(feet),
    )


class _Shape(NamedTuple):
    """One message shape for decoding: its struct and where its parts sit in the values."""

    struct: struct.Struct
    names: tuple  # the joint-name values as encoded: count, (size, bytes) per name
    names_end: int
    arrays: tuple[tuple[int, int], ...]  # (index of the count, count) of the three arrays
    feet: tuple[tuple[int, tuple], ...]  # (index of the id size, (size, id bytes)) per foot
    joint_names: tuple[str, ...]
    foot_ids: tuple[str, ...]


_BODY_START = 8  # values: sec, nanosec, frame size, frame, sequence, status, size, message
_BODY_END = _BODY_START + _BODY.size // 8
_FOOT_DOUBLES = _FOOT_VECTORS.size // 8
MAX_SHAPES = 64  # distinct (size, frame_id, status_message lengths); more decode field by field
_shapes: dict[tuple[int, int, int], _Shape] = {}


def _shape_key(b: bytes) -> tuple[int, int, int]:
    """(message size, frame_id size, status_message size): selects a known shape."""
    (frame_size,) = _U32.unpack_from(b, 12)
    (message_size,) = _U32.unpack_from(b, _align(_align(16 + frame_size, 8) + 9, 4))
    return len(b), frame_size, message_size


def _learn_shape(b: bytes, view: StateView) -> None:
    """Remember the shape of a message decoded field by field, so the next is one unpack."""
    key = _shape_key(b)
    if key in _shapes or len(_shapes) >= MAX_SHAPES:
        return
    arrays = (view.joint_positions, view.joint_velocities, view.joint_efforts)
    layout = _Layout(
        key[1] - 1,
        key[2] - 1,
        view.joint_names,
        tuple(len(a) for a in arrays),
        tuple(foot.foot_id for foot in view.feet),
    )
    if layout.struct.size != len(b) - _HEADER_SIZE:
        return  # padding the encoder would not write: keep decoding field by field
    # As struct unpacks them: each string's bytes end with its NUL.
    names = tuple(v + b'\0' if isinstance(v, bytes) else v for v in layout.names)
    i = _BODY_END + len(names)
    array_slots = []
    for values in arrays:
        array_slots.append((i, len(values)))
        i += 1 + len(values)
    feet = []
    for size, foot_id in layout.foot_ids:
        feet.append((i, (size, foot_id + b'\0')))
        i += 3 + _FOOT_DOUBLES
    _shapes[key] = _Shape(
        layout.struct,
        names,
        _BODY_END + len(names),
        tuple(array_slots),
        tuple(feet),
        tuple(view.joint_names),
        tuple(foot.foot_id for foot in view.feet),
    )


def _decode_known_shape(b: bytes) -> StateView | None:
    """One struct unpack for a message of a known shape; None if its shape is new."""
    if len(b) < 16:
        return None
    shape = _shapes.get(_shape_key(b))
    if shape is None:
        return None
    v = shape.struct.unpack_from(b, _HEADER_SIZE)
    if v[_BODY_END : shape.names_end] != shape.names:
        return None  # same sizes, other joint names
    arrays = []
    for index, count in shape.arrays:
        if v[index] != count:
            return None
        arrays.append(v[index + 1 : index + 1 + count])
    feet = []
    for (index, encoded_id), foot_id in zip(shape.feet, shape.foot_ids):
        if v[index : index + 2] != encoded_id:
            return None
        d = index + 3
        feet.append(
            FootView(
                foot_id, v[index + 2], v[d : d + 3], v[d + 3 : d + 6], v[d + 6 : d + 10],
                v[d + 10 : d + 13], v[d + 13 : d + 16],
            )
        )  # fmt: skip
    body = v[_BODY_START:_BODY_END]
    return StateView(
        v[0],
        v[1],
        v[3][:-1].decode(),
        v[4],
        v[5],
        v[7][:-1].decode(),
        body[0:3],
        body[3:7],
        body[7:10],
        body[10:13],
        shape.joint_names,
        *arrays,
        tuple(feet),
    )


def _align(offset: int, size: int) -> int:
    """Next offset aligned to `size`, counted from the end of the encapsulation header."""
    return offset + (-(offset - _HEADER_SIZE) % size)


def _string(b: bytes, o: int) -> tuple[str, int]:
    """A CDR string at aligned offset `o`: uint32 length with the NUL, bytes, NUL."""
    (n,) = _U32.unpack_from(b, o)
    if n == 0 or o + 4 + n > len(b):
        raise StateDecodeError(
            f'QuadrupedState of {len(b)} bytes is truncated or corrupt: '
            f'a string at byte {o} claims {n} bytes'
        )
    return b[o + 4 : o + 3 + n].decode(), o + 4 + n


def _doubles(b: bytes, o: int) -> tuple[tuple[float, ...], int]:
    """A CDR float64[] at aligned offset `o`: uint32 count, then aligned doubles."""
    (n,) = _U32.unpack_from(b, o)
    o += 4
    if n == 0:
        return (), o
    o = _align(o, 8)
    return struct.unpack_from(f'<{n}d', b, o), o + 8 * n


# --- encoding ------------------------------------------------------------------------------


class _Layout:
    """The struct format of one message shape (string and array lengths, fixed names), built once.

    The simulator's states all share one shape, so after the first message encoding is one
    `Struct.pack`. Offsets are counted from the end of the encapsulation header.
    """

    def __init__(
        self,
        frame_id_length: int,
        status_message_length: int,
        joint_names: tuple[str, ...],
        array_lengths: tuple[int, int, int],
        foot_ids: tuple[str, ...],
        foot_doubles: int = _FOOT_VECTORS.size // 8,
    ) -> None:
        self._codes: list[str] = ['<']
        self._size = 0
        self._aligned('iI')  # stamp
        self._string(frame_id_length)
        self._aligned('QB')  # sequence, status
        self._string(status_message_length)
        self._aligned('13d')  # body pose and twist
        self._aligned('I')  # joint_names count
        names = [name.encode() for name in joint_names]
        for name in names:
            self._string(len(name))
        for n in array_lengths:
            self._aligned('I')
            if n:
                self._aligned(f'{n}d')
        ids = [foot_id.encode() for foot_id in foot_ids]
        for foot_id in ids:
            self._string(len(foot_id))
            self._aligned('?')
            self._aligned(f'{foot_doubles}d')  # positions, orientation, force, torque
        self.struct = struct.Struct(''.join(self._codes))
        self.names = (len(names), *(v for name in names for v in (len(name) + 1, name)))
        self.foot_ids = [(len(foot_id) + 1, foot_id) for foot_id in ids]

    def _aligned(self, code: str) -> None:
        """Append `code` padded to the size of its first type (CDR aligns each primitive)."""
        pad = -self._size % struct.calcsize('<' + code.lstrip('0123456789')[0])
        if pad:
            self._codes.append(f'{pad}x')
        self._codes.append(code)
        self._size += pad + struct.calcsize('<' + code)

    def _string(self, length: int) -> None:
        """A uint32 length (with the NUL) and the bytes; struct pads the NUL."""
        self._aligned('I')
        self._codes.append(f'{length + 1}s')
        self._size += length + 1


# Keyed by the encoded lengths of the two free strings, so changing status messages of the
# same length share a layout.
_layout = functools.lru_cache(maxsize=64)(_Layout)


def encode_quadruped_state(state: StateView, with_foot_position: bool = True) -> bytes:
    """Pack `state` into the bytes rclpy would publish for the same QuadrupedState.

    with_foot_position=False writes the older FootState without foot_position (to convert or
    test bags of recording format 1).
    """
    feet = state.feet
    if len(feet) != _FEET:
        raise ValueError(f'QuadrupedState has exactly {_FEET} feet, got {len(feet)}')
    frame_id, message = state.frame_id.encode(), state.status_message.encode()
    positions, velocities, efforts = (
        state.joint_positions,
        state.joint_velocities,
        state.joint_efforts,
    )
    layout = _layout(
        len(frame_id),
        len(message),
        tuple(state.joint_names),
        (len(positions), len(velocities), len(efforts)),
        tuple(foot.foot_id for foot in feet),
        (_FOOT_VECTORS if with_foot_position else _FOOT_VECTORS_V1).size // 8,
    )
    values = [
        state.stamp_sec,
        state.stamp_nanosec,
        len(frame_id) + 1,
        frame_id,
        state.sequence,
        state.status,
        len(message) + 1,
        message,
        *state.position,
        *state.orientation,
        *state.linear_velocity,
        *state.angular_velocity,
        *layout.names,
        len(positions),
        *positions,
        len(velocities),
        *velocities,
        len(efforts),
        *efforts,
    ]
    for (id_size, foot_id), foot in zip(layout.foot_ids, feet):
        centre = foot.foot_position if with_foot_position else ()
        values += (
            id_size,
            foot_id,
            foot.in_contact,
            *foot.contact_position,
            *centre,
            *foot.foot_orientation,
            *foot.contact_force,
            *foot.contact_torque,
        )
    return CDR_LE_HEADER + layout.struct.pack(*values)
