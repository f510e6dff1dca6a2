"""Campaign folder: lock refusal, resume without overwriting, events as JSON lines."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from foothold_testing.stand_in import StandInGraph
from foothold_testing.supervision import drive
from process_supervisor.campaign import Campaign, EventLog, read_events
from process_supervisor.errors import CampaignLockedError, InputError

REASONED_EVENTS = (
    'crash',
    'exit',
    'hang',
    'start_timeout',
    'spawn_error',
    'lifetime',
    'restart',
    'stop',
    'failed',
)
HOLD_LOCK = (
    'import sys, time\n'
    'from process_supervisor.campaign import Campaign\n'
    'campaign = Campaign.open(sys.argv[1])\n'
    'print("locked", flush=True)\n'
    'time.sleep(60)\n'
)


def hold_campaign(folder: Path) -> subprocess.Popen[str]:
    """Another supervisor process holding the campaign folder."""
    proc = subprocess.Popen(
        [sys.executable, '-c', HOLD_LOCK, str(folder)],
        stdout=subprocess.PIPE,
        text=True,
        env=os.environ,
    )
    assert proc.stdout is not None and proc.stdout.readline().strip() == 'locked'
    return proc


def test_second_supervisor_is_refused(tmp_path: Path) -> None:
    """While a supervisor holds the folder, another is refused, naming the holder."""
    holder = hold_campaign(tmp_path / 'campaign')
    try:
        with pytest.raises(CampaignLockedError, match=f'pid": {holder.pid}.*stop it first'):
            Campaign.open(tmp_path / 'campaign')
    finally:
        holder.kill()
        holder.wait()
    Campaign.open(tmp_path / 'campaign').close()  # the lock died with its holder


def test_non_campaign_folder_is_refused(tmp_path: Path) -> None:
    """A folder with other content is not taken over."""
    (tmp_path / 'thesis.tex').write_text('precious')
    with pytest.raises(InputError, match='not a campaign folder'):
        Campaign.open(tmp_path)


def _without_disk(path: Path) -> dict:
    info = json.loads(path.read_text(encoding='utf-8'))
    assert 'campaign_id' in info and 'created' in info
    info.pop('disk', None)
    return info


@pytest.mark.slow
def test_resume_continues_without_overwriting(
    open_supervisor, fast_supervisor_config, tmp_path: Path
) -> None:
    """A second session appends events, gets new worker folders and keeps all earlier files."""
    folder = tmp_path / 'campaign'
    first = open_supervisor(fast_supervisor_config())
    first.start()
    drive(first, lambda: any((folder / 'recordings' / 's001-w0').glob('*.json')))
    first.stop()
    first.campaign.close()
    events_before = (folder / 'events.jsonl').read_bytes()
    # campaign.json's `disk` figures are restated at every session end; the rest must stay.
    info_before = _without_disk(folder / 'campaign.json')
    disk_before = json.loads((folder / 'campaign.json').read_text(encoding='utf-8'))['disk']
    files_before = {
        p: p.read_bytes()
        for p in folder.rglob('*')
        if p.is_file()
        and p.name not in ('summary.json', 'campaign.lock', 'events.jsonl', 'campaign.json')
    }
    assert any(p.suffix == '.mcap' for p in files_before)

    second = open_supervisor(fast_supervisor_config(), folder=folder)
    assert second.campaign.session_id == 's002'
    assert [w.worker_id for w in second.workers] == ['s002-w0']
    second.start()
    drive(second, lambda: second.workers[0].state.value == 'RUNNING')
    summary = second.stop()

    assert (folder / 'events.jsonl').read_bytes().startswith(events_before)
    for path, data in files_before.items():
        assert path.read_bytes() == data, f'{path} was changed'
    assert _without_disk(folder / 'campaign.json') == info_before
    disk_after = json.loads((folder / 'campaign.json').read_text(encoding='utf-8'))['disk']
    assert disk_after['bytes_in_whole_runs'] >= disk_before['bytes_in_whole_runs'] > 0
    assert (folder / 'recordings' / 's002-w0').is_dir()
    assert summary['sessions'] == ['s001', 's002']
    picks = [
        e['pick'] for e in read_events(folder / 'events.jsonl') if e['event'] == 'terrain_chosen'
    ]
    assert picks == list(range(len(picks)))  # the terrain rotation continued


@pytest.mark.slow
def test_events_are_json_lines_with_reasons(
    open_supervisor, fast_supervisor_config, tmp_path: Path
) -> None:
    """Every line parses, has time/session/event, and failures, stops, restarts give reasons."""
    crash = StandInGraph({'recorder': ['--exit-after', '0.3', '--exit-code', '5']})
    supervisor = open_supervisor(fast_supervisor_config(), crash)
    supervisor.start()
    drive(supervisor, lambda: len(supervisor.events.of_kind('restart')) >= 2)
    supervisor.stop()
    lines = (tmp_path / 'campaign' / 'events.jsonl').read_text().splitlines()
    events = [json.loads(line) for line in lines]
    kinds = {e['event'] for e in events}
    assert {
        'session_start',
        'terrain_chosen',
        'start',
        'crash',
        'stop',
        'restart',
        'session_end',
    } <= kinds
    for event in events:
        assert {'time', 'time_iso', 'session', 'event'} <= set(event)
        if event['event'] in REASONED_EVENTS:
            assert event['reason'], event
    crash_event = next(e for e in events if e['event'] == 'crash')
    assert 'exited with code 5' in crash_event['reason'] and crash_event['worker'] == 's001-w0'


def test_line_cut_by_a_crash_is_fenced_off(tmp_path: Path) -> None:
    """A session that died mid-line leaves a fragment; the next session's lines stay valid."""
    path = tmp_path / 'events.jsonl'
    path.write_text('{"event": "start"}\n{"event": "cra')
    log = EventLog(path, session='s002')
    log.emit('start', worker='w', reason='x')
    log.close()
    assert [e['event'] for e in read_events(path)] == ['start', 'start']


def test_events_round_trip(tmp_path: Path) -> None:
    """What emit() writes, read_events() returns unchanged."""
    path = tmp_path / 'events.jsonl'
    log = EventLog(path, session='s001', clock=lambda: 1000.0)
    written = [
        log.emit(
            'crash',
            worker='s001-w0',
            reason='recorder (pid 1) exited with code 3',
            exits=[{'name': 'recorder', 'returncode': 3}],
        ),
        log.emit('session_end', reason='duration reached'),
    ]
    log.close()
    assert list(read_events(path)) == written
    assert written[0]['time_iso'] == '1970-01-01T00:16:40.000+00:00'


@pytest.mark.skipif(not Path('/dev/full').exists(), reason='needs /dev/full')
def test_full_disk_does_not_stop_the_event_log(capsys) -> None:
    """Writing events to a full disk warns once and keeps the events in memory."""
    log = EventLog(Path('/dev/full'), session='s001')
    log.emit('crash', reason='a')
    log.emit('crash', reason='b')
    assert log.write_errors == 2 and len(log.of_kind('crash')) == 2
    log.close()
    assert capsys.readouterr().err.count('cannot write /dev/full') == 1
