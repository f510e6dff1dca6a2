"""The struct codec of QuadrupedState agrees with rclpy's serialization in both directions."""

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from foothold_msgs.msg import QuadrupedState
from foothold_msgs_py.quadruped_state_cdr import (
    FootView,
    StateDecodeError,
    StateView,
    decode_quadruped_state,
    encode_quadruped_state,
)

FOOT_IDS = ('LF', 'RF', 'LH', 'RH')


def random_view(
    rng: np.random.Generator, joints: int = 12, status_message: str = '', frame_id: str = 'world'
) -> StateView:
    def vec(n: int) -> tuple[float, ...]:
        return tuple(float(v) for v in rng.normal(size=n))

    feet = tuple(
        FootView(foot_id, bool(rng.integers(2)), vec(3), vec(3), vec(4), vec(3), vec(3))
        for foot_id in FOOT_IDS
    )
    return StateView(
        int(rng.integers(0, 2**31)),
        int(rng.integers(0, 10**9)),
        frame_id,
        int(rng.integers(0, 2**63)),
        int(rng.integers(0, 4)),
        status_message,
        vec(3),
        vec(4),
        vec(3),
        vec(3),
        tuple(f'{FOOT_IDS[i % 4]}_J{"x" * (i % 3)}{i}' for i in range(joints)),
        vec(joints),
        vec(joints),
        vec(joints),
        feet,
    )


def to_msg(view: StateView) -> QuadrupedState:
    msg = QuadrupedState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = view.stamp_sec, view.stamp_nanosec
    msg.header.frame_id = view.frame_id
    msg.sequence, msg.status, msg.status_message = view.sequence, view.status, view.status_message
    p, q = msg.body_pose.position, msg.body_pose.orientation
    p.x, p.y, p.z = view.position
    q.x, q.y, q.z, q.w = view.orientation
    lin, ang = msg.body_twist.linear, msg.body_twist.angular
    lin.x, lin.y, lin.z = view.linear_velocity
    ang.x, ang.y, ang.z = view.angular_velocity
    msg.joint_names = list(view.joint_names)
    msg.joint_positions = list(view.joint_positions)
    msg.joint_velocities = list(view.joint_velocities)
    msg.joint_efforts = list(view.joint_efforts)
    for out, foot in zip(msg.feet, view.feet, strict=True):
        out.foot_id, out.in_contact = foot.foot_id, foot.in_contact
        cp, fo = out.contact_position, out.foot_orientation
        cp.x, cp.y, cp.z = foot.contact_position
        fp = out.foot_position
        fp.x, fp.y, fp.z = foot.foot_position
        fo.x, fo.y, fo.z, fo.w = foot.foot_orientation
        f, t = out.contact_force, out.contact_torque
        f.x, f.y, f.z = foot.contact_force
        t.x, t.y, t.z = foot.contact_torque
    return msg


CASES = {
    'typical': {},
    'unhealthy with a message': {'status_message': 'foot LF 3.1 cm below the terrain'},
    'non-ascii message': {'status_message': 'Fuß unter Gelände, 5 mm'},
    'no joints': {'joints': 0},
    'one joint, odd frame': {'joints': 1, 'frame_id': 'map_odd'},
    'empty frame id': {'frame_id': ''},
}


@pytest.mark.parametrize('case', CASES)
def test_decode_reads_what_rclpy_serialized(case):
    rng = np.random.default_rng(len(case))
    for _ in range(20):
        view = random_view(rng, **CASES[case])
        assert decode_quadruped_state(serialize_message(to_msg(view))) == view


@pytest.mark.parametrize('case', CASES)
def test_encode_writes_what_rclpy_reads(case):
    rng = np.random.default_rng(100 + len(case))
    for _ in range(20):
        view = random_view(rng, **CASES[case])
        data = encode_quadruped_state(view)
        # Same length and fields; rclpy leaves its alignment padding uninitialised (and, for
        # empty float64[], reserves 8 bytes it does not use at the end).
        if view.joint_names:
            assert len(data) == len(serialize_message(to_msg(view)))
        assert deserialize_message(data, QuadrupedState) == to_msg(view)
        assert decode_quadruped_state(data) == view


def test_stamp_helpers():
    view = random_view(np.random.default_rng(1))._replace(stamp_sec=12, stamp_nanosec=5_000_000)
    assert view.stamp_ns == 12_005_000_000
    assert view.stamp_s == pytest.approx(12.005)


def test_truncated_bytes_are_refused_with_the_size():
    data = encode_quadruped_state(random_view(np.random.default_rng(2)))
    for cut in (3, 20, len(data) // 2, len(data) - 1):
        with pytest.raises(StateDecodeError, match=f'{cut} bytes'):
            decode_quadruped_state(data[:cut])


def test_big_endian_bytes_are_refused():
    data = bytearray(encode_quadruped_state(random_view(np.random.default_rng(3))))
    data[1] = 0x00  # CDR_BE
    with pytest.raises(StateDecodeError, match='little-endian'):
        decode_quadruped_state(bytes(data))


def test_encode_needs_four_feet():
    view = random_view(np.random.default_rng(4))
    with pytest.raises(ValueError, match='exactly 4 feet'):
        encode_quadruped_state(view._replace(feet=view.feet[:3]))


def test_messages_of_one_shape_keep_their_own_strings_and_values():
    """The encoder reuses one layout per shape: it must not reuse a previous state's text."""
    rng = np.random.default_rng(5)
    first = random_view(rng, status_message='trunk speed 60.1 m/s')
    second = random_view(rng, status_message='trunk speed 71.9 m/s')  # same length
    for view in (first, second, first):
        assert deserialize_message(encode_quadruped_state(view), QuadrupedState) == to_msg(view)


def test_foot_position_round_trips_beside_the_contact_point():
    """foot_position is its own field: a codec that dropped or swapped it would fail here."""
    view = random_view(np.random.default_rng(6))
    feet = tuple(
        foot._replace(contact_position=(1.0 + i, 2.0, 3.0), foot_position=(-1.0 - i, -2.0, 0.025))
        for i, foot in enumerate(view.feet)
    )
    view = view._replace(feet=feet)
    msg = deserialize_message(encode_quadruped_state(view), QuadrupedState)
    assert [(f.foot_position.x, f.foot_position.z) for f in msg.feet] == [
        (-1.0 - i, 0.025) for i in range(4)
    ]
    assert msg.feet[2].contact_position.x == 3.0
    assert decode_quadruped_state(serialize_message(msg)).feet == feet


def test_states_without_foot_position_decode_with_it_absent():
    """Bags of recording format 1 hold FootState without foot_position: read as NaN."""
    view = random_view(np.random.default_rng(7))
    old = encode_quadruped_state(view, with_foot_position=False)
    assert len(encode_quadruped_state(view)) - len(old) == 4 * 3 * 8
    decoded = decode_quadruped_state(old, with_foot_position=False)
    assert all(np.isnan(foot.foot_position).all() for foot in decoded.feet)
    assert decoded.feet == tuple(
        f._replace(foot_position=decoded.feet[0].foot_position) for f in view.feet
    )


def test_a_known_shape_with_other_names_or_values_decodes_as_itself():
    """The decoder unpacks a shape it has seen in one go: it must check the names."""
    rng = np.random.default_rng(5)
    first = random_view(rng)
    decode_quadruped_state(encode_quadruped_state(first))  # learns the shape
    joints_renamed = first._replace(joint_names=tuple(n[::-1] for n in first.joint_names))
    feet_renamed = first._replace(
        feet=tuple(foot._replace(foot_id=foot.foot_id[::-1]) for foot in first.feet)
    )
    other = random_view(rng)
    for view in (first, joints_renamed, feet_renamed, other, first):
        assert decode_quadruped_state(encode_quadruped_state(view)) == view
        assert decode_quadruped_state(serialize_message(to_msg(view))) == view
