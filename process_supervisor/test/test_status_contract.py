"""The status file's writer (robot supervisor) and readers (liveness, stand-in) agree."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

from foothold_supervisor.status_file import SupervisorStatus, read_status_file, write_status_file
from foothold_testing import stand_in
from foothold_testing.waiting import wait_until
from process_supervisor import liveness


def test_liveness_reads_what_the_robot_supervisor_writes(tmp_path: Path) -> None:
    path = tmp_path / 'status.json'
    written = SupervisorStatus(
        wall_time=time.time(),
        sim_time_s=12.5,
        runs_started=3,
        runs_completed=2,
        footholds_recorded=41,
        current_run_id='run_3',
        last_stop_reason='fell',
    )
    write_status_file(path, written)
    assert liveness.read_status(path) == written


def test_the_supervisor_reads_what_the_stand_in_writes(tmp_path: Path) -> None:
    path = tmp_path / 'status.json'
    proc = subprocess.Popen(
        [
            sys.executable,
            str(stand_in.SCRIPT),
            '--role',
            'robot_supervisor',
            '--status-file',
            str(path),
        ]
    )
    try:
        assert wait_until(path.exists), 'the stand-in wrote no status file'
        status = read_status_file(path)
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    assert status.runs_started >= 1 and status.sim_time_s >= 0.0
    assert status.current_run_id == f'run_{status.runs_started}'
