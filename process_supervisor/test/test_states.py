"""One test per transition of the worker state machine, with real child processes."""

from __future__ import annotations

import sys
import time
from dataclasses import replace

import pytest

from foothold_testing.stand_in import StandInGraph
from foothold_testing.supervision import FAST, drive, gone, in_state
from process_supervisor.config import BackoffPolicy, StopEscalation
from process_supervisor.errors import IllegalTransitionError
from process_supervisor.states import TRANSITIONS, WorkerState, check_transition

S = WorkerState
CRASHING_RECORDER = StandInGraph({'recorder': ['--exit-after', '0.3', '--exit-code', '3']})
SILENT_START = StandInGraph({'robot_supervisor': ['--start-delay', '30']})


def test_every_transition_has_its_test() -> None:
    """Each (A, B) of the table has a test_transition_a_to_b in this module."""
    module = sys.modules[__name__]
    for source, target in TRANSITIONS:
        name = f'test_transition_{source.value.lower()}_to_{target.value.lower()}'
        assert hasattr(module, name), f'missing {name}'


def test_illegal_transition_is_refused() -> None:
    """A change the table does not list raises (RUNNING -> BACKOFF must go through STOPPING)."""
    with pytest.raises(IllegalTransitionError, match='RUNNING -> BACKOFF'):
        check_transition(S.RUNNING, S.BACKOFF)


def test_transition_stopped_to_starting(make_worker) -> None:
    """start() chooses a terrain and spawns the three nodes as one process group."""
    worker = make_worker()
    worker.start(time.monotonic())
    assert worker.state is S.STARTING
    pids = worker.graph_pids()
    assert sorted(pids) == ['recorder', 'robot_supervisor', 'simulator']
    assert [e['event'] for e in worker.events.records] == ['terrain_chosen', 'start']
    assert worker.events.records[1]['pgid'] == worker.graph.pgid


def test_transition_starting_to_running(make_worker) -> None:
    """The first fresh status file makes the graph RUNNING."""
    worker = make_worker()
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.RUNNING))
    assert worker.monitor.status.sim_time_s >= 0
    assert worker.events.of_kind('running')[0]['instance'] == 1


def test_transition_starting_to_stopping(make_worker) -> None:
    """No status file within the start grace period is a hang at start."""
    worker = make_worker(SILENT_START, replace(FAST, start_grace_period_s=0.5))
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.STOPPING))
    assert (S.STARTING, S.STOPPING) in worker.history
    reason = worker.events.of_kind('start_timeout')[0]['reason']
    assert 'start grace period of 0.5 s' in reason


def test_transition_running_to_stopping(make_worker) -> None:
    """A node that exits with an unexpected code is a crash: the graph is torn down."""
    worker = make_worker(CRASHING_RECORDER)
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.STOPPING))
    assert (S.RUNNING, S.STOPPING) in worker.history
    crash = worker.events.of_kind('crash')[0]
    assert 'recorder' in crash['reason'] and 'exited with code 3' in crash['reason']
    assert crash['exits'][0]['returncode'] == 3


def test_transition_stopping_to_backoff(make_worker) -> None:
    """After a crash the graph is gone and the restart waits for the back-off delay."""
    worker = make_worker(CRASHING_RECORDER)
    worker.start(time.monotonic())
    old_pids = dict(worker.graph_pids())
    drive(worker, in_state(worker, S.BACKOFF))
    assert all(gone(pid) for pid in old_pids.values())
    restart = worker.events.of_kind('restart')[0]
    assert restart['cause'] == 'crash' and restart['delay_s'] == pytest.approx(0.05)


def test_transition_backoff_to_starting(make_worker) -> None:
    """Once the back-off delay is over a new graph starts, with a new terrain pick."""
    worker = make_worker(CRASHING_RECORDER)
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.BACKOFF))
    drive(worker, in_state(worker, S.STARTING))
    assert worker.instance == 2
    picks = worker.events.of_kind('terrain_chosen')
    assert [p['terrain'] for p in picks] == ['t0', 't1']


def test_transition_stopping_to_starting(make_worker) -> None:
    """The maximum lifetime restarts the graph cleanly (SIGINT sufficed) without back-off."""
    # A patient SIGINT timeout: under load the stand-ins may need more than FAST's 1 s.
    patient = StopEscalation(sigint_timeout_s=20.0, sigterm_timeout_s=5.0, sigkill_timeout_s=5.0)
    worker = make_worker(config=replace(FAST, max_graph_lifetime_s=0.8, stop=patient))
    worker.start(time.monotonic())
    drive(worker, lambda: worker.instance == 2)
    assert (S.STOPPING, S.STARTING) in worker.history
    stop = worker.events.of_kind('stop')[0]
    assert stop['cause'] == 'lifetime' and stop['signals'] == ['SIGINT']
    assert worker.events.of_kind('restart')[0]['delay_s'] == 0
    assert worker.consecutive_fast_failures == 0
    # The stand-in recorder finished its run in progress on SIGINT: nothing partial.
    assert not list(worker.setup.recordings_dir.glob('.*'))


def test_transition_stopping_to_stopped(make_worker) -> None:
    """A requested stop tears the graph down for good."""
    worker = make_worker()
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.RUNNING))
    pids = dict(worker.graph_pids())
    worker.request_stop()
    drive(worker, in_state(worker, S.STOPPED))
    assert (S.STOPPING, S.STOPPED) in worker.history
    assert all(gone(pid) for pid in pids.values())
    assert worker.events.of_kind('stop')[0]['reason'] == 'stop requested'


def test_transition_stopping_to_failed(make_worker) -> None:
    """The limit of fast consecutive failures reached: FAILED, with the last reason."""
    worker = make_worker(CRASHING_RECORDER, replace(FAST, max_fast_failures=2))
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.FAILED))
    assert (S.STOPPING, S.FAILED) in worker.history
    assert worker.instance == 2
    failed = worker.events.of_kind('failed')[0]
    assert '2 fast consecutive failures (limit 2)' in failed['reason']
    assert 'exited with code 3' in failed['reason']


def test_transition_backoff_to_stopped(make_worker) -> None:
    """A stop requested while waiting to restart ends the worker without a new graph."""
    config = replace(FAST, backoff=BackoffPolicy(initial_s=30.0, max_s=30.0))
    worker = make_worker(CRASHING_RECORDER, config)
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.BACKOFF))
    worker.request_stop()
    worker.tick(time.monotonic())
    assert worker.state is S.STOPPED and worker.instance == 1


def test_transition_failed_to_starting(make_worker) -> None:
    """An explicit start after FAILED tries again with a fresh failure count."""
    worker = make_worker(CRASHING_RECORDER, replace(FAST, max_fast_failures=1))
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.FAILED))
    worker.start(time.monotonic())
    assert worker.state is S.STARTING and worker.consecutive_fast_failures == 0
    assert (S.FAILED, S.STARTING) in worker.history
