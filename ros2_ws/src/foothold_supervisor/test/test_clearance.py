"""The robot supervisor's grants: windows renewed from judged stamps, the hold point."""

from __future__ import annotations

import pytest

from foothold_supervisor.clearance import Clearance
from foothold_supervisor.errors import SupervisorConfigError

PERIOD_S = 0.01


def judge_run(clearance: Clearance, start_s: float, states: int) -> list[float]:
    """Judge `states` states after `start_s`; the limits granted on the way."""
    limits = [clearance.begin_run()]
    for k in range(1, states + 1):
        stamp = start_s + k * PERIOD_S
        clearance.saw_state(stamp)
        limit = clearance.judged(stamp)
        if limit is not None:
            limits.append(limit)
    return limits


def test_first_run_starts_held_and_grants_a_window():
    clearance = Clearance(window_s=0.5)
    assert clearance.sim_held() and clearance.sim_time_s == 0.0
    assert clearance.begin_run() == 0.5 and not clearance.sim_held()


def test_grants_renew_every_half_window_and_are_the_same_every_time():
    limits = judge_run(Clearance(window_s=0.5), 0.0, 100)
    assert limits[:3] == pytest.approx([0.5, 0.75, 1.0])
    assert len(limits) == 5  # one grant per 25 states, not one per state
    assert limits == judge_run(Clearance(window_s=0.5), 0.0, 100)


def test_after_the_end_the_sim_is_held_once_it_reached_the_last_limit():
    clearance = Clearance(window_s=0.5)
    judge_run(clearance, 0.0, 30)  # the run ends at the state of 0.30 s
    clearance.end_run()
    assert clearance.judged(0.31) is None
    limit = clearance.until_s
    assert limit == pytest.approx(0.75)  # granted at the state of 0.25 s
    for k in range(31, 75):  # the simulator runs out its last window
        clearance.saw_state(k * PERIOD_S)
        assert not clearance.sim_held()
    clearance.saw_state(limit)
    assert clearance.sim_held()
    assert clearance.begin_run() == pytest.approx(limit + 0.5)
    assert clearance.run_start_s == pytest.approx(limit)


def test_window_must_be_positive():
    with pytest.raises(SupervisorConfigError, match='grant_window_s'):
        Clearance(window_s=0.0)
