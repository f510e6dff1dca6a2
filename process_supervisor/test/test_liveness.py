"""Liveness from outside: status file progress, recordings, stale files, bad files."""

from __future__ import annotations

import itertools
import json
import os
import time
from dataclasses import replace
from pathlib import Path

import pytest

from foothold_msgs_py.status_schema import SupervisorStatus
from foothold_testing.supervision import FAST
from process_supervisor.liveness import LivenessMonitor, count_recordings

CONFIG = replace(FAST, hang_timeout_s=10.0, foothold_stall_timeout_s=30.0)
# Every write gets a later mtime (1 ms apart), so the monitor sees each replace as a change
# even when the file system reuses the inode within its timestamp granularity.
_MTIMES_NS = itertools.count(time.time_ns(), 1_000_000)


def write_status(
    path: Path, sim_time_s: float, footholds: int = 0, wall_time: float | None = None
) -> None:
    """Replace the status file as the robot supervisor does."""
    data = {
        'wall_time': time.time() if wall_time is None else wall_time,
        'sim_time_s': sim_time_s,
        'runs_started': 1,
        'runs_completed': 0,
        'footholds_recorded': footholds,
        'current_run_id': 'r1',
        'last_stop_reason': None,
    }
    tmp = path.with_name('.status.tmp')
    tmp.write_text(json.dumps(data))
    mtime_ns = next(_MTIMES_NS)
    os.utime(tmp, ns=(mtime_ns, mtime_ns))
    tmp.replace(path)


def monitor(tmp_path: Path, config=CONFIG) -> LivenessMonitor:
    """A monitor started at now = 0."""
    (tmp_path / 'rec').mkdir(exist_ok=True)
    return LivenessMonitor(
        tmp_path / 'status.json', tmp_path / 'rec', config, spawned_wall=time.time(), now=0.0
    )


def test_ready_after_first_valid_status(tmp_path: Path) -> None:
    """No file: not ready; a valid file: ready with its values."""
    live = monitor(tmp_path)
    live.poll(1.0)
    assert not live.ready
    write_status(tmp_path / 'status.json', 2.5, footholds=7)
    live.poll(2.0)
    assert live.ready and live.status.footholds_recorded == 7


def test_not_ready_before_the_simulation_runs(tmp_path: Path) -> None:
    """The robot supervisor's status before the simulator is up (sim time 0) is not ready."""
    live = monitor(tmp_path)
    write_status(tmp_path / 'status.json', 0.0)
    live.poll(1.0)
    assert live.status is not None and not live.ready
    write_status(tmp_path / 'status.json', 0.25)
    live.poll(2.0)
    assert live.ready


def test_status_of_an_earlier_graph_does_not_count(tmp_path: Path) -> None:
    """A status written long before the spawn is left over, not a sign of life."""
    write_status(tmp_path / 'status.json', 100.0, wall_time=time.time() - 3600)
    live = monitor(tmp_path)
    live.poll(1.0)
    assert not live.ready


def test_hung_when_status_not_updated(tmp_path: Path) -> None:
    """No new status file for hang_timeout_s is a hang."""
    live = monitor(tmp_path)
    write_status(tmp_path / 'status.json', 1.0)
    live.poll(0.5)
    live.arm(0.5)
    assert live.hang_reason(10.0) is None
    assert 'not updated for 10.0 s (hang timeout 10 s)' in live.hang_reason(10.5)


def test_hung_when_sim_time_stuck_but_file_updated(tmp_path: Path) -> None:
    """The file keeps coming but sim_time_s does not advance: hung, saying so."""
    live = monitor(tmp_path)
    live.arm(0.0)
    for step in range(12):
        write_status(tmp_path / 'status.json', 4.0, footholds=step)
        live.poll(float(step))
    assert 'sim_time_s stuck at 4.000 s' in live.hang_reason(11.0)


def test_advancing_sim_time_is_alive(tmp_path: Path) -> None:
    """Sim time and footholds advancing: never hung."""
    live = monitor(tmp_path)
    live.arm(0.0)
    for step in range(40):
        write_status(tmp_path / 'status.json', float(step), footholds=step)
        live.poll(float(step))
        assert live.hang_reason(float(step)) is None


def test_foothold_stall(tmp_path: Path) -> None:
    """Sim advances but no foothold and no recording for the stall timeout: bad state."""
    live = monitor(tmp_path)
    live.arm(0.0)
    for step in range(31):
        write_status(tmp_path / 'status.json', float(step), footholds=3)
        live.poll(float(step))
    assert 'no new foothold or recording for 30.0 s' in live.hang_reason(30.0)


def test_new_recording_counts_as_progress(tmp_path: Path) -> None:
    """A finished recording appearing resets the foothold stall clock; partials do not count."""
    live = monitor(tmp_path)
    live.arm(0.0)
    (tmp_path / 'rec' / '.r1.json.partial').write_text('{}')
    (tmp_path / 'rec' / 'r1.json').write_text('{}')
    write_status(tmp_path / 'status.json', 29.0)
    live.poll(29.0)
    assert live.new_recordings == 1 and count_recordings(tmp_path / 'rec') == 1
    write_status(tmp_path / 'status.json', 50.0)
    live.poll(50.0)
    assert live.hang_reason(50.0) is None


def test_corrupt_status_is_counted_not_fatal(tmp_path: Path) -> None:
    """A bad status file is an error to report, not a crash of the supervisor."""
    live = monitor(tmp_path)
    (tmp_path / 'status.json').write_text('{"wall_time": 1')
    live.poll(1.0)
    assert not live.ready and live.read_errors == 1 and 'status.json' in live.last_error


@pytest.mark.parametrize(
    ('data', 'message'),
    [
        ([], 'not a JSON object'),
        ({'wall_time': 1}, "lacks keys.*'sim_time_s'"),
        (
            {
                'wall_time': 1,
                'sim_time_s': 'x',
                'runs_started': 0,
                'runs_completed': 0,
                'footholds_recorded': 0,
            },
            'wrong type',
        ),
    ],
)
def test_status_validation_names_the_problem(data, message) -> None:
    """Each malformed status says what is wrong."""
    with pytest.raises((TypeError, ValueError), match=message):
        SupervisorStatus.from_json(data)
