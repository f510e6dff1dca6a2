"""Supervisor: several workers, failure isolation, summary, /dev/shm cleanup, orphans."""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import psutil
import pytest

from foothold_testing.stand_in import StandInGraph
from foothold_testing.supervision import FAST, drive, gone
from foothold_testing.waiting import wait_until
from process_supervisor.collect import stop_on_signals
from process_supervisor.states import WorkerState
from process_supervisor.worker import MARKER_ENV

S = WorkerState


@pytest.mark.slow
def test_failing_worker_does_not_stop_the_other(open_supervisor, fast_supervisor_config) -> None:
    """Worker 0 fails fast until FAILED; worker 1 keeps collecting on its own domain."""
    crash_w0 = StandInGraph(per_worker={0: {'simulator': ['--exit-after', '0.1']}})
    config = fast_supervisor_config(workers=2, worker=replace(FAST, max_fast_failures=3))
    supervisor = open_supervisor(config, crash_w0)
    supervisor.start()
    w0, w1 = supervisor.workers
    # Leased machine-wide from the base up: other sessions may hold the first ones.
    assert w0.setup.domain_id != w1.setup.domain_id
    assert min(w0.setup.domain_id, w1.setup.domain_id) >= config.domain_id_base
    drive(supervisor, lambda: w0.state is S.FAILED)
    assert w1.state is S.RUNNING and w1.instance == 1
    sim_before = w1.monitor.status.sim_time_s
    drive(supervisor, lambda: w1.monitor.status.sim_time_s > sim_before)
    summary = supervisor.stop()
    assert summary['workers_failed'] == ['s001-w0']
    assert summary['restarts_by_cause'] == {'crash': 2}


def test_stop_writes_a_summary_with_the_numbers(
    open_supervisor, fast_supervisor_config, tmp_path: Path
) -> None:
    """summary.json: runs, footholds, restarts by cause, real-time factor, rate, files."""
    config = fast_supervisor_config(worker=replace(FAST, max_graph_lifetime_s=1.0))
    supervisor = open_supervisor(config)
    supervisor.start()
    drive(supervisor, lambda: supervisor.workers[0].instance == 2)
    summary = supervisor.stop()
    on_disk = json.loads((tmp_path / 'campaign' / 'summary.json').read_text())
    assert on_disk == summary
    assert summary['graphs'] == 2 and summary['restarts_by_cause'] == {'lifetime': 1}
    # Stand-in recordings hold no footholds: the graphs' own count is what moved.
    assert summary['footholds_reported_by_graphs'] > 0 and summary['footholds'] == 0
    assert summary['real_time_factor'] > 0
    assert summary['recordings']['verified'] and summary['recordings']['runs_complete'] >= 1
    assert summary['recordings']['partial_files'] == 0  # SIGINT let the recorder finish
    # Runs completed are the whole runs on disk, whatever the last status files said.
    assert summary['runs_completed'] == summary['recordings']['runs_complete']
    assert 'runs_completed_reported_by_graphs' in summary


def test_dead_shm_files_are_cleaned_at_start(
    open_supervisor, fast_supervisor_config, tmp_path: Path
) -> None:
    """Files of dead Fast DDS processes in the shm dir go, with an event."""
    shm = tmp_path / 'shm'
    shm.mkdir()
    (shm / 'fastrtps_port7411').write_bytes(b'\0')
    (shm / 'fastrtps_port7411_el').write_bytes(b'')
    supervisor = open_supervisor(fast_supervisor_config())
    supervisor.start()
    assert not list(shm.iterdir())
    assert supervisor.events.of_kind('shm_cleanup')[0]['removed'] == 2


def _wait_until_marked(pid: int) -> None:
    """Wait until the started process runs with the marker in its environment (exec done)."""

    def marked() -> bool:
        with contextlib.suppress(psutil.Error):
            return MARKER_ENV in psutil.Process(pid).environ()
        return False

    assert wait_until(marked), f'process {pid} never showed {MARKER_ENV} in its environment'


def test_orphans_of_a_dead_session_are_killed(open_supervisor, fast_supervisor_config) -> None:
    """A graph process left by a supervisor that died is stopped before new graphs start."""
    supervisor = open_supervisor(fast_supervisor_config())
    env = dict(os.environ)
    env[MARKER_ENV] = f'{supervisor.campaign.campaign_id}:s000-w0:0001'
    orphan = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'], env=env)
    try:
        _wait_until_marked(orphan.pid)
        supervisor.start()
        assert supervisor.events.of_kind('orphans_killed')[0]['pids'] == [orphan.pid]
        orphan.wait(timeout=5)
        assert gone(orphan.pid)
    finally:
        orphan.kill()


def test_progress_view_renders_workers_and_totals(open_supervisor, fast_supervisor_config) -> None:
    """The live table has a row per worker; the caption carries the totals and the rate."""
    from rich.console import Console

    from process_supervisor.progress import ProgressView, format_event

    supervisor = open_supervisor(fast_supervisor_config(workers=2))
    supervisor.start()
    drive(supervisor, lambda: all(w.state is S.RUNNING for w in supervisor.workers))
    view = ProgressView(Console(file=io.StringIO(), width=200), duration_s=60.0)
    table = view.render(supervisor, time.monotonic())
    assert table.row_count == 2
    assert 'footholds/h' in view.totals_line(supervisor, time.monotonic())
    start = supervisor.events.of_kind('start')[0]
    assert format_event(start).startswith('s001-w0 start: graph 1 on t0')


def test_signals_stop_cleanly_and_nohup_keeps_sighup_ignored(
    open_supervisor, fast_supervisor_config
) -> None:
    """Under nohup (SIGHUP ignored) a hangup does nothing; SIGTERM requests a clean stop."""
    supervisor = open_supervisor(fast_supervisor_config())
    previous = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        with stop_on_signals(supervisor):
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGHUP)
            assert not supervisor.stop_requested
            os.kill(os.getpid(), signal.SIGTERM)
            assert supervisor.stop_requested
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    finally:
        signal.signal(signal.SIGHUP, previous)
