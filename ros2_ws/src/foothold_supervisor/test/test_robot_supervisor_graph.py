"""The supervisor node as a separate process against a stand-in simulator + recorder."""

from __future__ import annotations

import json
import math
import shutil
import time
from pathlib import Path

import pytest
from ros_graph import GraphHarness

from foothold_sim.terrain import Terrain, save_terrain
from foothold_supervisor.errors import StatusFileError
from foothold_supervisor.status_file import read_status_file
from foothold_testing.waiting import wait_until as wait_for

STANDIN = Path(__file__).parent / 'standin_sim_recorder.py'
TIMEOUT_S = 40.0  # wall; the scenario below takes about 5 s on an idle machine
TERRAIN_SIZE_PX = 1101  # +-5.5 m: the 9.9 m rim fits inside the 0.2 m edge margin
RIM_RADIUS_M = 4.95


def read_events(path: Path) -> list[dict]:
    """The stand-in's event log (missing file = no events yet)."""
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


LIVES_ON_WATCH_S = 0.3


def test_supervisor_resets_records_stops_on_tilt_and_starts_next_run(
    ros_graph: GraphHarness, tmp_path: Path
):
    terrain_png = save_terrain(
        Terrain.flat(size_px=TERRAIN_SIZE_PX, terrain_id='flat_001'), tmp_path / 'terrains'
    ).with_suffix('.png')
    events_path, status_path = tmp_path / 'events.jsonl', tmp_path / 'status.json'
    executable = shutil.which('robot_supervisor')
    assert executable, 'robot_supervisor is not on PATH: source env.sh (after make setup)'
    # The supervisor starts first: it must wait for the services, not crash.
    ros_graph.start(
        'supervisor',
        [
            executable,
            '--ros-args',
            '-p',
            f'terrain_file:={terrain_png}',
            '-p',
            f'status_file:={status_path}',
            '-p',
            'seed:=7',
            '-p',
            'real_time_factor:=3.0',
            '-p',
            'settle_time_s:=1.0',
            '-p',
            'status_period_s:=0.2',
            '-p',
            'service_timeout_s:=1.0',
        ],
    )
    supervisor = ros_graph.processes['supervisor']
    # Up (its first status file written at start) before the stand-in offers any service.
    assert wait_for(status_path.exists, TIMEOUT_S), ros_graph.log('supervisor')
    assert supervisor.poll() is None, ros_graph.log('supervisor')
    ros_graph.start_python(
        'standin',
        STANDIN,
        '--events',
        str(events_path),
        '--tilt-after-s',
        '3.0',
        '--fail-first-reset',
        '--fail-first-start',
        '--slow-first-stop-s',
        '1.5',
    )

    def second_run_started() -> bool:
        return sum(e['event'] == 'start' and e['success'] for e in read_events(events_path)) >= 2

    def logs():
        return ros_graph.log('supervisor') + ros_graph.log('standin')

    assert wait_for(second_run_started, TIMEOUT_S), logs()
    events = read_events(events_path)
    kinds = [e['event'] for e in events if e['event'] in ('reset', 'start', 'stop')]

    assert {'event': 'set_parameter', 'name': 'real_time_factor', 'value': 3.0}.items() <= (
        next(e for e in events if e['event'] == 'set_parameter').items()
    )
    # Failed reset -> a new point; failed start -> retried; tilt -> stop with its reason;
    # unanswered stop -> retried.
    resets = [e for e in events if e['event'] == 'reset']
    assert [e['success'] for e in resets[:2]] == [False, True]
    assert (resets[0]['x'], resets[0]['y']) != (resets[1]['x'], resets[1]['y'])
    starts = [e for e in events if e['event'] == 'start']
    assert [e['success'] for e in starts[:2]] == [False, True]
    assert starts[1]['terrain_id'] == 'flat_001'
    assert kinds.index('stop') > kinds.index('start')
    stops = [e for e in events if e['event'] == 'stop']
    assert [e['reason'] for e in stops[:2]] == ['roll_pitch', 'roll_pitch']
    assert stops[0]['sim_time_s'] >= 3.0  # the stand-in tilts 3 s of sim time after the reset
    # The unanswered stop is retried until answered (the stand-in answers one call at a time,
    # so on a loaded machine a retry can time out behind the slow first one), then a reset.
    after_first_stop = kinds[kinds.index('stop') :]
    stops_in_a_row = next(i for i, kind in enumerate(after_first_stop) if kind != 'stop')
    assert stops_in_a_row >= 2 and after_first_stop[stops_in_a_row] == 'reset', kinds
    assert 'stop_recording did not answer in time' in ros_graph.log('supervisor')
    for reset in resets:
        assert math.hypot(reset['x'], reset['y']) == pytest.approx(RIM_RADIUS_M)
        yaw = reset['yaw']
        towards_centre_m = -math.cos(yaw) * reset['x'] - math.sin(yaw) * reset['y']
        assert towards_centre_m == pytest.approx(RIM_RADIUS_M)  # heading points at the centre
    # Walking: forward at the default speed, no turning; stopped before the stop call.
    speeds = [e['linear_x'] for e in events if e['event'] == 'cmd_vel']
    assert speeds[:2] == [0.15, 0.0]
    assert all(e['angular_z'] == 0.0 for e in events if e['event'] == 'cmd_vel')

    def status_counts_second_run() -> bool:
        try:
            return read_status_file(status_path).runs_started >= 2
        except StatusFileError:  # not written yet
            return False

    assert wait_for(status_counts_second_run, 5.0), logs()
    status = read_status_file(status_path)
    assert status.runs_completed >= 1
    assert status.footholds_recorded == 7 * status.runs_completed
    assert status.last_stop_reason == 'roll_pitch'
    run_ids = {e['recording_id'] for e in read_events(events_path) if e['event'] == 'start'}
    assert status.current_run_id in run_ids | {None}
    assert 3.0 < status.sim_time_s < 1000.0  # sim time by default (stand-in starts at 0)
    assert abs(status.wall_time - time.time()) < 5.0
    assert 'run flat_001_0001 ends: roll_pitch' in ros_graph.log('supervisor')
    # The late answer to the timed-out stop is ignored (the node lives on).
    assert wait_for(
        lambda: any(e['event'] == 'late_stop_answer' for e in read_events(events_path)), 5.0
    ), logs()
    # ...and keeps living: the node must not exit within a short watch
    assert not wait_for(
        lambda: ros_graph.processes['supervisor'].poll() is not None, LIVES_ON_WATCH_S
    ), logs()
    # SIGINT ends the node cleanly within the grace period (no SIGKILL needed).
    ros_graph.stop()
    assert ros_graph.processes['supervisor'].returncode == 0, logs()


def test_supervisor_without_terrain_file_exits_with_a_clear_message(ros_graph: GraphHarness):
    executable = shutil.which('robot_supervisor')
    assert executable, 'robot_supervisor is not on PATH: source env.sh (after make setup)'
    process = ros_graph.start('supervisor', [executable])
    assert process.wait(timeout=TIMEOUT_S) == 1
    assert 'terrain_file is empty' in ros_graph.log('supervisor')
