"""Robot-state inputs: foot id, roll and pitch, the other feet in the body frame, inradii."""

from __future__ import annotations

import math

import numpy as np
import pytest

from foothold_learning.state_inputs import (
    STATE_FEATURE_NAMES,
    STATE_FEATURES,
    other_feet,
    roll_pitch_yaw,
    state_features,
)


def quaternion(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """x y z w of ZYX Euler angles (an independent formula: the product of three turns)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


# A standing crawl: LF, RF, LH, RH at the corners of a 0.5 m x 0.3 m rectangle.
FEET = np.array([[0.25, 0.15, 0.0], [0.25, -0.15, 0.0], [-0.25, 0.15, 0.0], [-0.25, -0.15, 0.0]])


def test_roll_pitch_yaw_round_trip():
    for angles in ((0.1, -0.2, 2.5), (-0.4, 0.3, -1.0), (0.0, 0.0, math.pi / 2)):
        assert roll_pitch_yaw(quaternion(*angles))[0] == pytest.approx(angles, abs=1e-12)


def test_other_feet_skip_the_foot_itself_in_id_order():
    others = other_feet(np.array([0, 3]), np.stack([FEET, FEET]))
    np.testing.assert_array_equal(others[0], FEET[[1, 2, 3]])
    np.testing.assert_array_equal(others[1], FEET[[0, 1, 2]])


def test_features_of_a_level_stance_facing_forward():
    f = state_features([0], quaternion(0.0, 0.0, 0.0), FEET[:1], other_feet([0], FEET[None]))
    assert f.shape == (1, STATE_FEATURES) == (1, len(STATE_FEATURE_NAMES))
    named = dict(zip(STATE_FEATURE_NAMES, f[0]))
    assert [named[f'foot_is_{k}'] for k in ('LF', 'RF', 'LH', 'RH')] == [1, 0, 0, 0]
    assert named['roll_rad'] == named['pitch_rad'] == 0.0
    # RF is 0.3 m to the right of LF; LH 0.5 m behind
    assert (named['other_1_x_body_m'], named['other_1_y_body_m']) == pytest.approx((0, -0.3))
    assert (named['other_2_x_body_m'], named['other_2_y_body_m']) == pytest.approx((-0.5, 0))
    # LF-RF-LH: a right triangle with legs 0.3 and 0.5, inradius (a + b - c) / 2
    legs = (0.3 + 0.5 - math.hypot(0.3, 0.5)) / 2
    assert named['support_inradius_12_m'] == pytest.approx(legs, rel=1e-6)


def test_the_body_frame_turns_with_the_yaw_and_ignores_nothing_else():
    yaw, roll, pitch = 0.7, 0.05, -0.1
    turn = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    world = FEET.copy()
    world[:, :2] = FEET[:, :2] @ turn.T + [3.0, -2.0]  # the same stance, turned and moved
    level = state_features([2], quaternion(0, 0, 0), FEET[2:3], other_feet([2], FEET[None]))
    turned = state_features(
        [2], quaternion(roll, pitch, yaw), world[2:3], other_feet([2], world[None])
    )
    np.testing.assert_allclose(turned[0, 6:], level[0, 6:], atol=1e-6)
    assert turned[0, 4:6] == pytest.approx((roll, pitch), abs=1e-6)


def test_a_candidate_on_the_line_of_two_feet_makes_a_flat_triangle():
    candidate = np.array([[0.0, 0.0, 0.0]])  # LF moved to the middle of RF and LH
    f = state_features([0], quaternion(0, 0, 0), candidate, other_feet([0], FEET[None]))
    named = dict(zip(STATE_FEATURE_NAMES, f[0]))
    assert named['support_inradius_12_m'] == pytest.approx(0.0, abs=1e-9)  # RF, LH
    assert named['support_inradius_13_m'] > 0.05 and named['support_inradius_23_m'] > 0.05


def test_an_unknown_foot_is_refused():
    with pytest.raises(ValueError, match='foot index must be 0..3'):
        state_features([4], quaternion(0, 0, 0), FEET[:1], other_feet([0], FEET[None]))
