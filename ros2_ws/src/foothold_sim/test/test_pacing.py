"""Real-time pacing: sleeps to the factor, never catches up after a stall, 0 = no sleeping."""

from __future__ import annotations

import pytest

from foothold_sim.pacing import MAX_LAG_S, RealTimePacer


class FakeClock:
    """A wall clock that only moves when the pacer sleeps or the test says so."""

    def __init__(self) -> None:
        self.now = 100.0
        self.slept: list[float] = []

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now += seconds


def test_factor_two_sleeps_half_the_sim_time():
    clock = FakeClock()
    pacer = RealTimePacer(2.0, clock=clock, sleep=clock.sleep)
    pacer.wait(10.0)  # anchors
    pacer.wait(11.0)
    pacer.wait(12.0)
    assert clock.slept == pytest.approx([0.5, 0.5])


def test_zero_means_as_fast_as_possible():
    clock = FakeClock()
    pacer = RealTimePacer(0.0, clock=clock, sleep=clock.sleep)
    for t in range(10):
        pacer.wait(float(t))
    assert clock.slept == []


def test_a_long_stall_is_not_caught_up():
    clock = FakeClock()
    pacer = RealTimePacer(1.0, clock=clock, sleep=clock.sleep)
    pacer.wait(0.0)
    clock.now += MAX_LAG_S + 5.0  # e.g. paused, or a slow subscriber
    pacer.wait(0.1)
    pacer.wait(0.2)
    assert clock.slept == pytest.approx([0.1])


def test_negative_factor_is_refused_with_a_hint():
    with pytest.raises(ValueError, match='use 0 for as fast as possible'):
        RealTimePacer(-1.0)
