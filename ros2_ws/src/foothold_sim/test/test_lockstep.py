"""The simulator's lockstep gate: holds at a reset, steps only as far as granted."""

from __future__ import annotations

from foothold_sim.lockstep import Grant, LockstepGate

STATE_PERIOD_S = 0.01


def test_free_running_gate_always_steps_and_takes_cmd_vel():
    gate = LockstepGate(enabled=False)
    assert gate.may_advance(1e6) and gate.takes_cmd_vel


def test_gate_holds_until_a_grant_of_the_run_then_up_to_its_limit():
    gate = LockstepGate(enabled=True, time_s=0.0)
    assert not gate.may_advance(STATE_PERIOD_S) and not gate.takes_cmd_vel
    assert gate.on_grant(Grant(run_start_s=0.0, until_s=0.5, speed_mps=0.15, yaw_rate_radps=0.0))
    assert gate.command == (0.15, 0.0)
    assert gate.may_advance(0.5) and not gate.may_advance(0.5 + STATE_PERIOD_S)


def test_a_reset_holds_again_and_grants_of_the_run_before_are_ignored():
    gate = LockstepGate(enabled=True, time_s=0.0)
    gate.on_grant(Grant(0.0, 0.5, 0.15, 0.0))
    gate.on_reset(0.5)
    assert gate.command == (0.0, 0.0) and not gate.may_advance(0.51)
    assert not gate.on_grant(Grant(0.0, 0.9, 0.15, 0.0))  # late grant of the old run
    assert gate.grants_stale == 1 and not gate.may_advance(0.51)
    assert gate.on_grant(Grant(0.5, 1.0, 0.15, 0.0)) and gate.may_advance(1.0)


def test_limits_never_go_back_and_sim_time_round_off_is_tolerated():
    gate = LockstepGate(enabled=True)
    gate.on_grant(Grant(0.0, 0.7, 0.1, 0.0))
    gate.on_grant(Grant(0.0, 0.6, 0.1, 0.0))  # reordered older limit
    assert gate.until_s == 0.7
    assert gate.may_advance(70 * 0.01)  # 0.7000000000000001


def test_no_state_goes_out_before_every_reader_is_matched():
    gate = LockstepGate(enabled=True, min_subscribers=2)
    gate.on_grant(Grant(0.0, 0.5, 0.1, 0.0))
    assert not gate.may_advance(0.01, subscribers=1)
    assert gate.may_advance(0.01, subscribers=2)
