"""Fields read at fixed offsets agree with the full decode, whatever the message shape."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from foothold_msgs_py.quadruped_state_cdr import (
    FootView,
    StateDecodeError,
    StateView,
    decode_quadruped_state,
    encode_quadruped_state,
)
from foothold_msgs_py.state_fields import (
    BODY_DOUBLES,
    FOOT_DOUBLES,
    FieldReader,
    field_struct,
    state_offsets,
)


def view(
    rng: np.random.Generator,
    joint_names: tuple[str, ...],
    message: str = '',
    foot_ids: tuple[str, ...] = ('LF', 'RF', 'LH', 'RH'),
) -> StateView:
    def vec(n: int) -> tuple[float, ...]:
        return tuple(float(v) for v in rng.normal(size=n))

    feet = tuple(
        FootView(i, bool(rng.integers(2)), vec(3), vec(3), vec(4), vec(3), vec(3))
        for i in foot_ids
    )
    n = len(joint_names)
    sec, nanosec = int(rng.integers(0, 2**31)), int(rng.integers(0, 10**9))
    return StateView(
        sec, nanosec, 'world', int(rng.integers(0, 2**63)), int(rng.integers(0, 4)), message,
        vec(3), vec(4), vec(3), vec(3), joint_names, vec(n), vec(n), vec(n), feet,
    )  # fmt: skip


def everything(data: bytes) -> tuple:
    """Every fixed-offset field of `data`, read back with plain struct calls."""
    o = state_offsets(data)
    body = struct.unpack_from(f'<{BODY_DOUBLES}d', data, o.body)
    feet = tuple(
        (foot_id, data[c] != 0, struct.unpack_from(f'<{FOOT_DOUBLES}d', data, v))
        for foot_id, c, v in zip(o.foot_ids, o.feet_in_contact, o.feet_vectors)
    )
    stamp = struct.unpack_from('<iI', data, o.stamp)
    return stamp, struct.unpack_from('<QB', data, o.sequence), body, feet


def expected(v: StateView) -> tuple:
    feet = tuple(
        (f.foot_id, f.in_contact, (*f.contact_position, *f.foot_position, *f.foot_orientation,
                                   *f.contact_force, *f.contact_torque))
        for f in v.feet
    )  # fmt: skip
    body = (*v.position, *v.orientation, *v.linear_velocity, *v.angular_velocity)
    return (v.stamp_sec, v.stamp_nanosec), (v.sequence, v.status), body, feet


@pytest.mark.parametrize(
    'names, message',
    [
        (tuple(f'J{i}' for i in range(12)), ''),
        ((), 'exploded: joint velocity 1e9'),
        (('a', 'bb', 'ccc'), 'x'),
    ],
)
def test_offsets_give_the_decoded_values(names, message):
    rng = np.random.default_rng(3)
    for _ in range(5):
        v = view(rng, names, message)
        data = encode_quadruped_state(v)
        assert decode_quadruped_state(data) == v
        assert everything(data) == expected(v)


def test_same_size_with_other_foot_ids_is_read_at_its_own_offsets():
    rng = np.random.default_rng(4)
    first = view(rng, ('ab',), foot_ids=('A', 'BBB', 'LH', 'RH'))
    other = view(rng, ('ab',), foot_ids=('AAA', 'B', 'LH', 'RH'))  # the first foot's block moves
    assert len(encode_quadruped_state(first)) == len(encode_quadruped_state(other))
    for v in (first, other, first):  # each shape cached in turn: the cache must tell them apart
        assert everything(encode_quadruped_state(v)) == expected(v)


def test_a_field_reader_unpacks_only_its_fields():
    rng = np.random.default_rng(5)
    v = view(rng, tuple(f'J{i}' for i in range(12)))
    reader = FieldReader(
        lambda o: [(o.stamp, 'iI'), (o.body + 8, 'd'), (o.feet_in_contact[3], '?')]
    )
    for _ in range(2):  # the second read takes the cached Struct
        assert reader.read(encode_quadruped_state(v)) == (
            v.stamp_sec, v.stamp_nanosec, v.position[1], v.feet[3].in_contact,
        )  # fmt: skip


def test_corrupt_messages_are_refused_with_the_decoder_error():
    rng = np.random.default_rng(6)
    data = encode_quadruped_state(view(rng, ('a',)))
    state_offsets(data)
    for bad in (data[:-9], data[:20], b'\x01\x00' + data[2:]):
        with pytest.raises(StateDecodeError):
            state_offsets(bad)


def test_overlapping_fields_are_refused():
    assert field_struct([(4, 'iI'), (16, 'd')]).size == 24
    with pytest.raises(ValueError, match='overlaps'):
        field_struct([(4, 'd'), (8, 'd')])
