"""Worker behaviour: back-off, hangs, stuck processes, escalation, restart policy."""

from __future__ import annotations

import os
import signal
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from foothold_testing.stand_in import StandInGraph
from foothold_testing.supervision import FAST, drive, gone, in_state
from process_supervisor.config import RestartPolicy, StopEscalation
from process_supervisor.process_group import Command
from process_supervisor.progress import format_event
from process_supervisor.states import WorkerState

S = WorkerState


@pytest.mark.slow
def test_crash_restarts_with_growing_backoff(make_worker) -> None:
    """Each fast consecutive crash doubles the delay before the restart."""
    crashing = StandInGraph({'recorder': ['--exit-after', '0.2', '--exit-code', '3']})
    worker = make_worker(crashing, replace(FAST, max_fast_failures=10))
    worker.start(time.monotonic())
    drive(worker, lambda: len(worker.events.of_kind('restart')) >= 3)
    delays = [e['delay_s'] for e in worker.events.of_kind('restart')]
    assert delays == pytest.approx([0.05, 0.1, 0.2])
    assert worker.stats.restarts['crash'] == 3


def test_crash_reason_shows_the_last_log_line_and_the_log_path(make_worker) -> None:
    """The console line of a crash says why (the node's last line) and where its log is."""
    crashing = StandInGraph({'recorder': ['--exit-after', '0.2', '--exit-code', '3']})
    worker = make_worker(crashing, replace(FAST, max_fast_failures=10))
    worker.start(time.monotonic())
    drive(worker, lambda: bool(worker.events.of_kind('crash')))
    reason = worker.events.of_kind('crash')[0]['reason']
    assert 'exited with code 3: recorder: exiting with code 3 (--exit-after)' in reason
    log = Path(reason.rsplit('(log ', 1)[1].rstrip(')'))
    assert log.name == 'recorder.log' and log.is_file()
    assert str(log) in format_event(worker.events.of_kind('crash')[0])


def test_sigstopped_node_is_hung_and_restarted(make_worker) -> None:
    """A node stopped with SIGSTOP is seen by psutil, the graph restarted, the node gone."""
    worker = make_worker()
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.RUNNING))
    stopped_pid = worker.graph_pids()['robot_supervisor']
    os.kill(stopped_pid, signal.SIGSTOP)
    drive(worker, lambda: worker.instance == 2 and worker.state is S.RUNNING)
    hang = worker.events.of_kind('hang')[0]
    assert f'robot_supervisor (pid {stopped_pid})' in hang['reason']
    assert "'stopped'" in hang['reason']
    assert gone(stopped_pid)


@pytest.mark.slow
def test_frozen_sim_time_is_a_hang(make_worker) -> None:
    """A live graph whose status stops advancing is hung after hang_timeout_s."""
    frozen = StandInGraph(per_instance={1: {'robot_supervisor': ['--freeze-after', '0.3']}})
    config = replace(FAST, hang_timeout_s=1.0)
    worker = make_worker(frozen, config)
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.RUNNING))
    took_s = drive(worker, lambda: bool(worker.events.of_kind('hang')))
    assert took_s >= config.hang_timeout_s * 0.9
    assert 'not updated for' in worker.events.of_kind('hang')[0]['reason']
    drive(worker, lambda: worker.instance == 2 and worker.state is S.RUNNING)


def test_stuck_graph_is_killed_with_escalation(make_worker, tmp_path: Path) -> None:
    """Nodes ignoring SIGINT and SIGTERM are SIGKILLed, their grandchildren too."""
    pid_file = tmp_path / 'grandchild.pid'
    stubborn = StandInGraph(
        {'simulator': ['--ignore-signals', '--grandchild', '--grandchild-pid-file', str(pid_file)]}
    )
    config = replace(FAST, stop=StopEscalation(0.3, 0.3, 2.0))
    worker = make_worker(stubborn, config)
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.RUNNING))
    drive(worker, pid_file.exists)
    grandchild = int(pid_file.read_text())
    worker.request_stop()
    drive(worker, in_state(worker, S.STOPPED))
    stop = worker.events.of_kind('stop')[0]
    assert stop['signals'] == ['SIGINT', 'SIGTERM', 'SIGKILL']
    assert stop['holdouts']['SIGTERM'][0].startswith('simulator (pid ')
    assert '; needed SIGTERM for simulator' in format_event(stop)
    assert stop['survivors'] == []
    assert gone(grandchild)


def test_force_stop_skips_to_sigkill(make_worker, tmp_path: Path) -> None:
    """A second Ctrl-C (force) does not wait for the SIGINT and SIGTERM timeouts."""
    ready = tmp_path / 'ready'
    stubborn = StandInGraph({'recorder': ['--ignore-signals', '--ready-file', str(ready)]})
    worker = make_worker(stubborn, replace(FAST, stop=StopEscalation(30.0, 30.0, 2.0)))
    worker.start(time.monotonic())
    drive(worker, lambda: worker.state is S.RUNNING and ready.exists())
    worker.request_stop()
    worker.tick(time.monotonic())
    worker.request_stop(force=True)
    took_s = drive(worker, in_state(worker, S.STOPPED))
    assert took_s < 5.0
    assert worker.events.of_kind('stop')[0]['signals'][-1] == 'SIGKILL'


def test_on_failure_policy_does_not_restart_expected_exit(make_worker) -> None:
    """restart_policy on-failure: a node exiting with code 0 ends the worker (STOPPED)."""
    clean_exit = StandInGraph({'simulator': ['--exit-after', '0.3', '--exit-code', '0']})
    worker = make_worker(clean_exit, replace(FAST, restart_policy=RestartPolicy.ON_FAILURE))
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.STOPPED))
    assert worker.events.of_kind('exit')[0]['exits'][0]['returncode'] == 0
    assert not worker.events.of_kind('restart')


def test_always_policy_restarts_expected_exit(make_worker) -> None:
    """restart_policy always (default): even a clean exit restarts the incomplete graph."""
    clean_exit = StandInGraph(
        per_instance={1: {'simulator': ['--exit-after', '0.3', '--exit-code', '0']}}
    )
    worker = make_worker(clean_exit)
    worker.start(time.monotonic())
    drive(worker, lambda: worker.instance == 2)
    assert worker.events.of_kind('restart')[0]['cause'] == 'exit'


def test_signal_death_is_a_crash_naming_the_signal(make_worker) -> None:
    """A SIGKILLed node is reported as killed by SIGKILL."""
    worker = make_worker()
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.RUNNING))
    os.kill(worker.graph_pids()['simulator'], signal.SIGKILL)
    drive(worker, in_state(worker, S.BACKOFF, S.STARTING))
    assert 'was killed by SIGKILL' in worker.events.of_kind('crash')[0]['reason']


def test_missing_executable_is_a_spawn_error(make_worker, tmp_path: Path) -> None:
    """A command that cannot start is a failure with a message naming the executable."""
    missing = tmp_path / 'no_such_node'

    def builder(launch):
        return [Command('simulator', (str(missing),))]

    worker = make_worker(builder, replace(FAST, max_fast_failures=1))
    worker.start(time.monotonic())
    drive(worker, in_state(worker, S.FAILED))
    reason = worker.events.of_kind('spawn_error')[0]['reason']
    assert str(missing) in reason and 'check that the executable exists' in reason


def test_graph_processes_get_the_graph_environment(make_worker, tmp_path: Path) -> None:
    """Every node runs with its worker's ROS_DOMAIN_ID, the DDS profile and the RMW."""
    out = tmp_path / 'env.txt'
    # Written aside and renamed, so the file never exists half-written when the test reads it.
    code = (
        'import os, time; keys = ("ROS_DOMAIN_ID", "FASTRTPS_DEFAULT_PROFILES_FILE",'
        f' "RMW_IMPLEMENTATION"); tmp = {str(out) + ".part"!r};'
        ' open(tmp, "w").write(" ".join(os.environ[k] for k in keys));'
        f' os.replace(tmp, {str(out)!r}); time.sleep(30)'
    )

    def builder(launch):
        return [*StandInGraph()(launch)[:2], Command('recorder', (sys.executable, '-c', code))]

    worker = make_worker(builder, index=3)
    worker.start(time.monotonic())
    drive(worker, out.exists)
    domain, profile, rmw = out.read_text().split()
    assert domain == '43' and rmw == 'rmw_fastrtps_cpp'
    assert profile.endswith('process_supervisor/fastdds_loopback.xml') and Path(profile).is_file()
    worker.request_stop(force=True)
    drive(worker, in_state(worker, S.STOPPED))
