"""The run state machine: one test per transition, counters, refused events."""

from __future__ import annotations

import pytest

from foothold_supervisor.errors import RunStateError, SupervisorConfigError
from foothold_supervisor.run_state import TRANSITIONS, RunEvent, RunState, RunStateMachine


def walking(machine: RunStateMachine | None = None) -> RunStateMachine:
    """A machine in WALKING with run 'r1'."""
    machine = machine or RunStateMachine()
    machine.begin()
    machine.reset_succeeded()
    machine.start_succeeded('r1')
    return machine


def test_idle_to_resetting_on_begin():
    machine = RunStateMachine()
    assert machine.state is RunState.IDLE
    assert machine.begin() is RunState.RESETTING


def test_resetting_to_starting_on_reset_success():
    machine = RunStateMachine()
    machine.begin()
    assert machine.reset_succeeded() is RunState.STARTING_RECORDING


def test_resetting_stays_on_reset_failure():
    machine = RunStateMachine()
    machine.begin()
    assert machine.reset_failed() is RunState.RESETTING
    assert machine.runs_started == 0


def test_starting_to_walking_counts_the_run():
    machine = walking()
    assert machine.state is RunState.WALKING
    assert (machine.runs_started, machine.current_run_id) == (1, 'r1')


def test_starting_retries_then_gives_up_to_resetting():
    machine = RunStateMachine(max_start_attempts=3)
    machine.begin()
    machine.reset_succeeded()
    assert machine.start_failed() is RunState.STARTING_RECORDING
    assert machine.start_failed() is RunState.STARTING_RECORDING
    assert machine.start_failed() is RunState.RESETTING
    machine.reset_succeeded()  # a fresh reset grants fresh attempts
    assert machine.start_failed() is RunState.STARTING_RECORDING


def test_walking_to_stopping_on_deviation():
    machine = walking()
    assert machine.deviation('roll_pitch') is RunState.STOPPING
    assert machine.stop_reason == machine.last_stop_reason == 'roll_pitch'
    assert machine.current_run_id == 'r1'


def test_stopping_to_resetting_on_stop_success_counts_footholds():
    machine = walking()
    machine.deviation('no_movement')
    assert machine.stop_succeeded(footholds_recorded=42) is RunState.RESETTING
    assert (machine.runs_completed, machine.footholds_recorded) == (1, 42)
    assert machine.current_run_id is None
    assert machine.last_stop_reason == 'no_movement'


def test_stopping_retries_then_gives_the_run_up():
    machine = walking(RunStateMachine(max_stop_attempts=2))
    machine.deviation('terrain_edge')
    assert machine.stop_failed() is RunState.STOPPING
    assert machine.stop_reason == 'terrain_edge'
    assert machine.stop_failed() is RunState.RESETTING
    assert (machine.runs_completed, machine.current_run_id) == (0, None)
    assert machine.last_stop_reason == 'terrain_edge'


def test_resetting_to_done_when_the_runs_are_used_up():
    machine = RunStateMachine()
    machine.begin()
    assert machine.finish() is RunState.DONE
    with pytest.raises(RunStateError):
        machine.begin()


def test_second_run_counts_up():
    machine = walking()
    machine.deviation('roll_pitch')
    machine.stop_succeeded(5)
    machine.reset_succeeded()
    machine.start_succeeded('r2')
    machine.deviation('feet_in_air')
    machine.stop_succeeded(6)
    assert (machine.runs_started, machine.runs_completed, machine.footholds_recorded) == (2, 2, 11)


@pytest.mark.parametrize('state', list(RunState))
def test_events_outside_the_table_are_refused(state):
    allowed = {event for (s, event) in TRANSITIONS if s is state}
    for event in set(RunEvent) - allowed:
        machine = RunStateMachine()
        machine.state = state
        with pytest.raises(RunStateError, match=str(event)):
            machine._fire(event)
        assert machine.state is state


def test_deviation_while_not_walking_is_a_bug():
    machine = RunStateMachine()
    machine.begin()
    with pytest.raises(RunStateError):
        machine.deviation('roll_pitch')


def test_attempt_counts_must_be_positive():
    with pytest.raises(SupervisorConfigError):
        RunStateMachine(max_start_attempts=0)
