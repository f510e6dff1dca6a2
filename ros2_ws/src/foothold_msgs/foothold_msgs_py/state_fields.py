"""Read a few fields of a serialized QuadrupedState at fixed offsets, skipping the rest.

The robot supervisor and the recorder judge or record every state but use neither the joints
nor the strings: a full `decode_quadruped_state` unpacks 161 values and builds ~30 tuples.
All states of one simulator share one shape, so once a message of that shape has been
decoded in full (which also checks it), each field sits at a known byte offset and one
`struct.Struct` with pad bytes reads exactly what a caller needs. A message whose shape is
new, or whose joint names, array counts or foot ids differ, is decoded in full first.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import NamedTuple

from foothold_msgs_py.quadruped_state_cdr import (
    CDR_LE_HEADER,
    decode_quadruped_state,
)

_U32 = struct.Struct('<I')
_HEADER_SIZE = len(CDR_LE_HEADER)
BODY_DOUBLES = 13  # position 3, orientation 4, linear velocity 3, angular velocity 3
# contact_position 3, foot_position 3, foot_orientation 4, contact_force 3, contact_torque 3
FOOT_DOUBLES = 16
MAX_OFFSET_SHAPES = 64  # like quadruped_state_cdr.MAX_SHAPES; more are read in full each time


class StateOffsets(NamedTuple):
    """Byte offsets (from the start of the message) of one message shape's fields."""

    stamp: int  # int32 sec, uint32 nanosec
    sequence: int  # uint64
    status: int  # uint8
    body: int  # BODY_DOUBLES float64
    feet_in_contact: tuple[int, ...]  # bool per foot
    feet_vectors: tuple[int, ...]  # FOOT_DOUBLES float64 per foot
    foot_ids: tuple[str, ...]
    fixed: tuple[tuple[int, bytes], ...]  # (offset, bytes) that make the shape: names, counts


def _aligned(offset: int, size: int) -> int:
    return offset + (-(offset - _HEADER_SIZE) % size)


def _skip_string(b: bytes, o: int) -> tuple[int, int]:
    """(start, end) of the CDR string at `o` (its uint32 length included)."""
    o = _aligned(o, 4)
    (n,) = _U32.unpack_from(b, o)
    return o, o + 4 + n


def _walk(b: bytes) -> StateOffsets:
    """The offsets of a message that decode_quadruped_state has accepted."""
    fixed = []
    _, o = _skip_string(b, 12)  # frame_id after the stamp
    sequence = _aligned(o, 8)
    status = sequence + 8
    _, o = _skip_string(b, status + 1)  # status_message
    body = _aligned(o, 8)
    o = _aligned(body + 8 * BODY_DOUBLES, 4)
    (count,) = _U32.unpack_from(b, o)
    names_start, o = o, o + 4
    for _ in range(count):
        _, o = _skip_string(b, o)
    fixed.append((names_start, b[names_start:o]))
    for _ in range(3):  # joint_positions, joint_velocities, joint_efforts
        o = _aligned(o, 4)
        (n,) = _U32.unpack_from(b, o)
        fixed.append((o, b[o : o + 4]))
        o += 4
        if n:
            o = _aligned(o, 8) + 8 * n
    in_contact, vectors, foot_ids = [], [], []
    for _ in range(4):
        start, o = _skip_string(b, o)
        fixed.append((start, b[start:o]))
        foot_ids.append(b[start + 4 : o - 1].decode())
        in_contact.append(o)
        vectors.append(_aligned(o + 1, 8))
        o = vectors[-1] + 8 * FOOT_DOUBLES
    return StateOffsets(
        4, sequence, status, body, tuple(in_contact), tuple(vectors), tuple(foot_ids), tuple(fixed)
    )


# (size, frame_id size, status_message size) -> (Struct of the fixed bytes, them, offsets)
_known: dict[tuple[int, int, int], tuple[struct.Struct, tuple[bytes, ...], StateOffsets]] = {}


def _key(b: bytes) -> tuple[int, int, int]:
    (frame_size,) = _U32.unpack_from(b, 12)
    (message_size,) = _U32.unpack_from(b, _aligned(_aligned(16 + frame_size, 8) + 9, 4))
    return len(b), frame_size, message_size


def state_offsets(data: bytes) -> StateOffsets:
    """The field offsets of `data`; StateDecodeError if it is not a whole QuadrupedState."""
    try:
        key = _key(data) if data[:2] == CDR_LE_HEADER[:2] else None
    except struct.error:
        key = None
    known = _known.get(key)
    if known is not None:
        check, expected, offsets = known
        if check.unpack_from(data) == expected:  # the joint names, counts and foot ids
            return offsets
    decode_quadruped_state(data)  # raises StateDecodeError with the reason
    offsets = _walk(data)
    if key is not None and known is None and len(_known) < MAX_OFFSET_SHAPES:
        check = field_struct([(offset, f'{len(value)}s') for offset, value in offsets.fixed])
        _known[key] = check, tuple(value for _, value in offsets.fixed), offsets
    return offsets


class FieldReader:
    """Reads `fields(offsets)` of each message with one Struct per message shape."""

    def __init__(self, fields) -> None:
        """`fields(offsets)` -> ascending, non-overlapping (byte offset, struct code) pairs."""
        self._fields = fields
        self._structs: dict[StateOffsets, struct.Struct] = {}
        self._last: tuple[StateOffsets | None, struct.Struct | None] = (None, None)

    def read(self, data: bytes) -> tuple:
        """The values of the fields of `data`, in order; StateDecodeError if it is corrupt."""
        return self.read_with_offsets(data)[1]

    def read_with_offsets(self, data: bytes) -> tuple[StateOffsets, tuple]:
        """(the offsets of `data`'s shape, the values of the fields), as `read`."""
        offsets = state_offsets(data)
        last, reader = self._last
        if offsets is not last:  # the same shape as before is the same object: no hashing
            reader = self._structs.get(offsets)
            if reader is None:
                reader = self._structs[offsets] = field_struct(self._fields(offsets))
            self._last = offsets, reader
        return offsets, reader.unpack_from(data)


def field_struct(fields: Sequence[tuple[int, str]]) -> struct.Struct:
    """A little-endian Struct that unpacks `code` at each `offset`, skipping the bytes between."""
    codes, at = ['<'], 0
    for offset, code in fields:
        if offset < at:
            raise ValueError(f'field at byte {offset} overlaps the one before (ends at {at})')
        if offset > at:
            codes.append(f'{offset - at}x')
        codes.append(code)
        at = offset + struct.calcsize('<' + code)
    return struct.Struct(''.join(codes))
