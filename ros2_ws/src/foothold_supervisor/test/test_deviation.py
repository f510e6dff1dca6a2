"""Each deviation reason on synthetic samples, plus settle time and debounce."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from foothold_supervisor.deviation import (
    DeviationMonitor,
    DeviationThresholds,
    StateSample,
    StopReason,
    roll_pitch_rad,
)
from foothold_supervisor.errors import SupervisorConfigError

HALF_EXTENT_M = 10.24  # a 2049 px terrain at 1 cm
SETTLE_S = DeviationThresholds().settle_time_s
RATE_HZ = 100.0
ALL_DOWN = (True, True, True, True)


def quaternion(roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> tuple:
    """(x, y, z, w) of Z-Y-X Euler angles."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def sample(
    t_s: float,
    x_m: float = -4.95,
    y_m: float = 0.0,
    roll_deg: float = 0.0,
    pitch_deg: float = 0.0,
    yaw_deg: float = 0.0,
    feet: tuple = ALL_DOWN,
    ok: bool = True,
) -> StateSample:
    """A state at sim time t_s."""
    q = quaternion(math.radians(roll_deg), math.radians(pitch_deg), math.radians(yaw_deg))
    return StateSample(
        stamp_s=t_s, status_ok=ok, x_m=x_m, y_m=y_m, orientation_xyzw=q, feet_in_contact=feet
    )


def monitor(**overrides) -> DeviationMonitor:
    """A monitor on a 2049 px terrain whose run starts at t = 0."""
    m = DeviationMonitor(DeviationThresholds(**overrides), HALF_EXTENT_M, HALF_EXTENT_M)
    assert m.update(sample(0.0)) is None
    return m


def walk(m: DeviationMonitor, t0_s: float, t1_s: float, speed_mps: float = 0.15, **kwargs):
    """Feed samples of a walk along +x from t0 to t1; return the first reason and its time."""
    for i in range(int((t1_s - t0_s) * RATE_HZ) + 1):
        t = t0_s + i / RATE_HZ
        reason = m.update(sample(t, x_m=-4.95 + speed_mps * t, **kwargs))
        if reason is not None:
            return reason, t
    return None, None


def test_normal_walk_has_no_deviation():
    assert walk(monitor(), 0.0, 60.0) == (None, None)


@pytest.mark.parametrize(
    ('roll_deg', 'pitch_deg'), [(41, 0), (-41, 0), (0, 41), (0, -41), (180, 0), (30, 89)]
)
def test_roll_or_pitch_beyond_40_deg(roll_deg, pitch_deg):
    m = monitor()
    assert m.update(sample(SETTLE_S + 1, roll_deg=roll_deg, pitch_deg=pitch_deg)) == (
        StopReason.ROLL_PITCH
    )


@pytest.mark.parametrize('yaw_deg', [0, 90, 179, -135])
def test_tilt_within_limit_at_any_heading_is_normal(yaw_deg):
    m = monitor()
    assert m.update(sample(SETTLE_S + 1, roll_deg=39, yaw_deg=yaw_deg)) is None
    assert m.update(sample(SETTLE_S + 1.1, pitch_deg=-39, yaw_deg=yaw_deg)) is None


def test_roll_pitch_of_a_known_quaternion():
    roll, pitch = roll_pitch_rad(*quaternion(0.3, -0.2, 2.5))
    assert (roll, pitch) == pytest.approx((0.3, -0.2))
    assert all(math.isnan(v) for v in roll_pitch_rad(0.0, 0.0, 0.0, 0.0))


def test_nan_orientation_counts_as_tilt():
    m = monitor()
    bad = StateSample(SETTLE_S + 1, True, 0.0, 0.0, (math.nan, 0.0, 0.0, 1.0), ALL_DOWN)
    assert m.update(bad) == StopReason.ROLL_PITCH


@pytest.mark.parametrize(('x_m', 'y_m'), [(10.1, 0.0), (-10.1, 0.0), (0.0, 10.05), (3.0, -10.2)])
def test_within_edge_margin(x_m, y_m):
    m = monitor()
    assert m.update(sample(SETTLE_S + 1, x_m=x_m, y_m=y_m)) == StopReason.TERRAIN_EDGE


def test_just_inside_the_margin_is_normal():
    m = monitor()
    assert m.update(sample(SETTLE_S + 1, x_m=10.0, y_m=-10.0)) is None


def test_three_feet_in_air_longer_than_debounce():
    m = monitor()
    three_up = (True, False, False, False)
    t = SETTLE_S + 1
    assert m.update(sample(t, feet=three_up)) is None
    assert m.update(sample(t + 0.4, x_m=-4.8, feet=three_up)) is None
    assert m.update(sample(t + 0.51, x_m=-4.7, feet=three_up)) == StopReason.FEET_IN_AIR


def test_flickering_contacts_do_not_trigger():
    m = monitor()
    reason, _ = walk(m, SETTLE_S, SETTLE_S + 10, feet=(True, False, False, False))
    assert reason == StopReason.FEET_IN_AIR  # lasting loss: triggers
    m = monitor()
    for i in range(1000):  # 3 feet up every other sample (10 ms), for 10 s
        feet = (True, False, False, False) if i % 2 else (True, True, False, True)
        assert m.update(sample(SETTLE_S + i / RATE_HZ, x_m=-4.95 + 0.0015 * i, feet=feet)) is None


def test_crawl_swing_one_foot_up_is_normal():
    m = monitor()
    assert walk(m, SETTLE_S, SETTLE_S + 20, feet=(True, True, False, True)) == (None, None)


def test_no_movement_for_more_than_15_s():
    m = monitor()
    reason, t = walk(m, SETTLE_S, SETTLE_S + 30, speed_mps=0.0)
    assert reason == StopReason.NO_MOVEMENT
    assert t == pytest.approx(SETTLE_S + 15.0, abs=0.02)


def test_jitter_inside_the_disc_is_no_movement():
    m = monitor()
    reason = None
    for i in range(int(20 * RATE_HZ)):
        t = SETTLE_S + i / RATE_HZ
        reason = m.update(sample(t, x_m=-4.95 + 0.04 * math.sin(i), y_m=0.02 * math.cos(i)))
        if reason:
            break
    assert reason == StopReason.NO_MOVEMENT


def test_slow_walk_is_movement():
    assert walk(monitor(), 0.0, 40.0, speed_mps=0.01) == (None, None)


def test_sim_unhealthy_at_once_even_while_settling():
    m = monitor()
    assert m.update(sample(0.1, ok=False)) == StopReason.SIM_UNHEALTHY


def test_settle_time_ignores_the_drop():
    m = monitor()
    for i in range(int(SETTLE_S * RATE_HZ) - 1):  # tumbling, feet up, at the edge
        t = (i + 1) / RATE_HZ
        assert m.update(sample(t, x_m=10.2, roll_deg=90, feet=(False,) * 4)) is None
    assert m.update(sample(SETTLE_S, x_m=10.2)) == StopReason.TERRAIN_EDGE


def test_settle_counts_from_the_first_sample_of_the_run():
    m = monitor()
    m.begin_run()
    assert m.update(sample(100.0)) is None
    assert m.update(sample(100.0 + SETTLE_S - 0.01, roll_deg=90)) is None
    assert m.update(sample(100.0 + SETTLE_S, roll_deg=90)) == StopReason.ROLL_PITCH


def test_begin_run_forgets_the_no_movement_window():
    m = monitor()
    assert walk(m, SETTLE_S, SETTLE_S + 14, speed_mps=0.0) == (None, None)
    m.begin_run()
    assert walk(m, 20.0, 20.0 + SETTLE_S + 14, speed_mps=0.0) == (None, None)


def test_sim_time_going_backwards_restarts_the_run():
    m = monitor()
    assert m.update(sample(50.0)) is None
    assert m.update(sample(0.5, roll_deg=90)) is None  # simulator restarted: settling again


@pytest.mark.parametrize(
    'overrides',
    [
        {'max_roll_pitch_deg': 0.0},
        {'max_feet_in_air': 4},
        {'edge_margin_m': -0.1},
        {'no_movement_timeout_s': 0.0},
        {'settle_time_s': -1.0},
    ],
)
def test_bad_thresholds_are_refused(overrides):
    with pytest.raises(SupervisorConfigError, match=next(iter(overrides))):
        DeviationThresholds(**overrides)


def test_thesis_defaults():
    t = DeviationThresholds()
    assert (t.max_roll_pitch_deg, t.max_feet_in_air, t.edge_margin_m, t.no_movement_timeout_s) == (
        40.0,
        2,
        0.2,
        15.0,
    )
    assert [str(r) for r in StopReason] == [
        'sim_unhealthy',
        'roll_pitch',
        'terrain_edge',
        'feet_in_air',
        'no_movement',
    ]


def test_a_front_foot_at_the_edge_stops_the_run_before_the_body_gets_there():
    m = monitor()
    body_inside = sample(SETTLE_S + 1, x_m=9.8, y_m=0.0)
    feet = ((10.1, 0.2), (10.1, -0.2), (9.5, 0.2), (9.5, -0.2))
    assert m.update(replace(body_inside, feet_xy_m=feet)) == StopReason.TERRAIN_EDGE
