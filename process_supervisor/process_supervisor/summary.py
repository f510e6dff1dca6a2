"""Campaign summary, recomputed from events.jsonl of every session plus the recordings."""

from __future__ import annotations

from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from process_supervisor.campaign import EVENTS_FILE, RECORDINGS_DIR, read_events
from process_supervisor.config import format_duration
from process_supervisor.cpu_use import cpu_use, cpu_use_rows
from process_supervisor.disk import megabytes
from process_supervisor.verify import RecordingReader, verify_recordings

SECONDS_PER_HOUR = 3600.0
KILOBYTE = 1e3


def _session_wall_s(events: list[dict[str, Any]]) -> float:
    """Wall time of all sessions: session_start to session_end (or the last event if it died)."""
    first: dict[str, float] = {}
    last: dict[str, float] = {}
    for event in events:
        session = event.get('session', '?')
        first.setdefault(session, event['time'])
        last[session] = event['time']
    return sum(last[s] - first[s] for s in first)


def campaign_summary(folder: Path, reader: RecordingReader | None = None) -> dict[str, Any]:
    """Runs, footholds, restarts by cause, real-time factor and rates over the whole campaign."""
    events = [e for e in read_events(folder / EVENTS_FILE) if 'time' in e]
    stops = [e for e in events if e['event'] == 'stop']
    restarts = Counter(e.get('cause', '?') for e in events if e['event'] == 'restart')
    footholds = sum(int(e.get('footholds', 0)) for e in stops)
    runs_started = sum(int(e.get('runs_started', 0)) for e in stops)
    runs_completed = sum(int(e.get('runs_completed', 0)) for e in stops)
    sim_time_s = sum(float(e.get('sim_time_s', 0.0)) for e in stops)
    uptime_s = sum(float(e.get('uptime_s', 0.0)) for e in stops)
    wall_s = _session_wall_s(events)
    per_worker: dict[str, Counter[str]] = defaultdict(Counter)
    for e in stops:
        per_worker[e.get('worker', '?')]['footholds'] += int(e.get('footholds', 0))
        per_worker[e.get('worker', '?')]['graphs'] += 1
    recordings = verify_recordings(folder / RECORDINGS_DIR, reader)
    summary = {
        'campaign': str(folder),
        'sessions': sorted({e.get('session', '?') for e in events}),
        'wall_time_s': round(wall_s, 3),
        'graphs': len(stops),
        'runs_started': runs_started,
        # Whole runs on disk (exact); the graphs' last status files may predate their last run.
        'runs_completed': recordings.runs_complete,
        'runs_completed_reported_by_graphs': runs_completed,
        # Runs started whose recording is not whole on disk (a run the recorder closed on
        # SIGINT after the last status file counts as kept).
        'runs_lost': max(runs_started - recordings.runs_complete, 0),
        # Footholds in whole recordings on disk (exact); the robot supervisors' status files
        # also count the runs that were lost, so that figure is kept separately.
        'footholds': recordings.footholds,
        'footholds_reported_by_graphs': footholds,
        'footholds_per_hour': (
            round(recordings.footholds / wall_s * SECONDS_PER_HOUR, 1) if wall_s else 0.0
        ),
        'sim_time_s': round(sim_time_s, 3),
        'graph_uptime_s': round(uptime_s, 3),
        'real_time_factor': round(sim_time_s / uptime_s, 3) if uptime_s else 0.0,
        'restarts': sum(restarts.values()),
        'restarts_by_cause': dict(sorted(restarts.items())),
        'workers_failed': sorted({e['worker'] for e in events if e['event'] == 'failed'}),
        'terrains_used': dict(
            sorted(
                Counter(
                    e.get('terrain', '?') for e in events if e['event'] == 'terrain_chosen'
                ).items()
            )
        ),
        'per_worker': {w: dict(c) for w, c in sorted(per_worker.items())},
        'recordings': recordings.to_json(),
        # Disk one foothold costs with both formats (JSON + MCAP) of the whole runs.
        'bytes_per_foothold': round(recordings.bytes_per_foothold, 1),
        'bytes_on_disk': recordings.bytes_complete + recordings.bytes_partial,
    }
    summary['cpu'] = cpu_use(events, stops, sim_time_s, recordings.footholds)
    per_node = _per_node(events)
    if per_node:  # --backend ray
        summary['per_node'] = per_node
    return summary


def _per_node(events: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Runs and footholds landed at the driver, by the Ray node that recorded them."""
    per_node: dict[str, dict[str, Any]] = {}
    for event in events:
        node = event.get('node')
        if node is None or event['event'] not in ('run_received', 'actor_ready'):
            continue
        entry = per_node.setdefault(node, {'runs': 0, 'footholds': 0, 'workers': []})
        if event['event'] == 'run_received':
            entry['runs'] += 1
            entry['footholds'] += int(event.get('footholds', 0))
        elif event.get('worker') not in entry['workers']:
            entry['workers'].append(event.get('worker'))
    return dict(sorted(per_node.items()))


def print_summary(summary: dict[str, Any], console: Console) -> None:
    """The summary as a table for people."""
    table = Table(title=f'Campaign {summary["campaign"]}', show_header=False)
    table.add_column('what', style='bold')
    table.add_column('value')
    recordings = summary['recordings']
    by_cause = ', '.join(f'{c} {n}' for c, n in summary['restarts_by_cause'].items()) or 'none'
    rows = [
        ('sessions', ', '.join(summary['sessions'])),
        ('wall time', format_duration(summary['wall_time_s'])),
        ('graphs started and stopped', str(summary['graphs'])),
        ('runs completed / lost', f'{summary["runs_completed"]} / {summary["runs_lost"]}'),
        ('footholds', str(summary['footholds'])),
        ('footholds per hour', f'{summary["footholds_per_hour"]:.0f}'),
        ('sim real-time factor', f'{summary["real_time_factor"]:.2f}'),
        ('restarts', f'{summary["restarts"]} ({by_cause})'),
        ('failed workers', ', '.join(summary['workers_failed']) or 'none'),
        (
            'recordings on disk',
            (
                f'{recordings["runs_complete"]} complete runs,'
                f' {recordings["partial_files"]} partial files'
            ),
        ),
        (
            'files verified',
            'yes' if recordings['verified'] else f'NO: {len(recordings["corrupt"])} corrupt',
        ),
    ]
    if 'bytes_per_foothold' in summary:
        rows.append(
            (
                'disk per foothold',
                f'{summary["bytes_per_foothold"] / KILOBYTE:.1f} kB (JSON + MCAP;'
                f' {megabytes(recordings.get("bytes_complete", 0))} in whole runs)',
            )
        )
    rows.extend(cpu_use_rows(summary.get('cpu')))
    for node, entry in summary.get('per_node', {}).items():
        rows.append(
            (
                f'node {node}',
                f'{entry["footholds"]} footholds in {entry["runs"]} runs'
                f' ({", ".join(entry["workers"])})',
            )
        )
    for row in rows:
        table.add_row(*row)
    console.print(table)
