"""CDR of the standard viewer messages, made by the rosbags serializer (ROS 2 Jazzy types).

`serialize` is rosbags' own serializer. The recorder is CPU-critical and writes /tf and
/joint_states many times per wall second: building and serializing a TFMessage of 17
transforms through rosbags costs several hundred microseconds. `CdrLayout` has rosbags
serialize one message of a fixed shape (frame names, joint names, array lengths) once, with
a distinct sentinel in every number that changes, finds where each sentinel landed, and
afterwards packs only those numbers into the same bytes with one `struct.Struct.pack` call.
The bytes are rosbags' bytes; tests check them equal to `serialize` of the same message.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from functools import cache
from typing import Any

from rosbags.typesys import Stores, get_typestore

from foothold_recorder.errors import ViewerError

STORE = Stores.ROS2_JAZZY
# Sentinel families tried in turn until every sentinel's bytes occur exactly once.
_SENTINEL_BASES = (7.123456789e11, 3.3333333e-7, -9.87654321e13)
_INT_SENTINEL_BASES = (0x5EED0000, 0x6B1D0000, 0x4C3A0000)


@cache
def typestore() -> Any:
    """The rosbags typestore of ROS 2 Jazzy (built once per process)."""
    return get_typestore(STORE)


def msg_type(name: str) -> Any:
    """The rosbags message class of `pkg/msg/Type`."""
    return typestore().types[name]


def serialize(message: Any, type_name: str) -> bytes:
    """CDR (little endian, with its encapsulation header) of a rosbags message object."""
    return bytes(typestore().serialize_cdr(message, type_name))


def deserialize(data: bytes, type_name: str) -> Any:
    """The rosbags message object of CDR `data`."""
    return typestore().deserialize_cdr(data, type_name)


@cache
def message_definition(type_name: str) -> str:
    """The ros2msg schema text of a type, nested definitions included (as rosbag2 stores it)."""
    text, _ = typestore().generate_msgdef(type_name, ros_version=2)
    return text


def _sentinel(code: str, index: int, family: int) -> float | int:
    if code in 'dfe':
        base = _SENTINEL_BASES[family]
        # float32 sentinels must survive the round trip: integers below 2**24 do.
        return float(0x500000 + 17 * index + 1000 * family) if code == 'f' else base + index
    return _INT_SENTINEL_BASES[family] + index


class CdrLayout:
    """One message shape: rosbags' bytes with the changing numbers patched per message.

    `build(values)` returns the rosbags message with `values[i]` in the i-th changing field;
    `codes[i]` is that field's struct code ('d' float64, 'f' float32, 'i' int32, 'I' uint32).
    """

    def __init__(
        self, type_name: str, build: Callable[[Sequence[Any]], Any], codes: Sequence[str]
    ) -> None:
        self.type_name = type_name
        self._build = build
        self.codes = tuple(codes)
        for family in range(len(_SENTINEL_BASES)):
            sentinels = [_sentinel(code, i, family) for i, code in enumerate(self.codes)]
            template = serialize(build(sentinels), type_name)
            offsets = self._find(template, sentinels)
            if offsets is not None:
                break
        else:
            raise ViewerError(f'{type_name}: the changing fields could not be located')
        # The template with the changing bytes zeroed, and a Struct that packs only them
        # (pad bytes are zeros): OR-ing the two, as integers, gives the message's bytes.
        order = sorted(range(len(self.codes)), key=offsets.__getitem__)
        base, fmt, at = bytearray(template), ['<'], 0
        for value_index in order:
            offset, code = offsets[value_index], self.codes[value_index]
            size = struct.calcsize('<' + code)
            if offset < at:
                raise ViewerError(f'{type_name}: overlapping changing fields')
            fmt.append(f'{offset - at}x' if offset > at else '')
            fmt.append(code)
            base[offset : offset + size] = bytes(size)
            at = offset + size
        fmt.append(f'{len(template) - at}x' if at < len(template) else '')
        self._struct = struct.Struct(''.join(fmt))
        self._base = int.from_bytes(base, 'little')
        self._order = None if order == sorted(order) == list(range(len(order))) else order
        self.size = len(template)

    def _find(self, template: bytes, sentinels: Sequence[Any]) -> list[int] | None:
        offsets = []
        for code, value in zip(self.codes, sentinels):
            pattern = struct.pack('<' + code, value)
            at = template.find(pattern)
            if at < 0 or template.find(pattern, at + 1) >= 0:
                return None  # absent or ambiguous: try another sentinel family
            offsets.append(at)
        return offsets

    def pack(self, values: Sequence[Any]) -> bytes:
        """The CDR bytes of the message holding `values` in its changing fields."""
        if self._order is not None:
            values = [values[i] for i in self._order]
        packed = int.from_bytes(self._struct.pack(*values), 'little')
        return (packed | self._base).to_bytes(self.size, 'little')

    def reference(self, values: Sequence[Any]) -> bytes:
        """The same message serialized by rosbags field by field (for checks; slow)."""
        return serialize(self._build(values), self.type_name)
