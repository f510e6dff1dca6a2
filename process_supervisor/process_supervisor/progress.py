"""Live progress of a campaign (rich) and one-line renderings of events."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Self

from rich.console import Console
from rich.live import Live
from rich.table import Table

from process_supervisor.config import format_duration
from process_supervisor.disk import megabytes
from process_supervisor.states import WorkerState

if TYPE_CHECKING:
    from process_supervisor.collect import Supervisor

REFRESH_S = 1.0
# Without a terminal (nohup, a log file) one plain line per minute instead of a live table.
PLAIN_PROGRESS_INTERVAL_S = 60.0
SECONDS_PER_HOUR = 3600.0
STATE_STYLES = {
    WorkerState.RUNNING: 'green',
    WorkerState.STARTING: 'cyan',
    WorkerState.STOPPING: 'yellow',
    WorkerState.BACKOFF: 'magenta',
    WorkerState.FAILED: 'bold red',
    WorkerState.STOPPED: 'dim',
}
_QUIET_EVENTS = frozenset({'running', 'terrain_chosen', 'run_received'})


def _names(processes: list[str]) -> str:
    """'recorder simulator' from ProcessGroup.describe_members() entries 'name (pid N, ...)'."""
    return ' '.join(entry.partition(' (')[0] for entry in processes) or 'none'


def format_event(record: dict[str, Any]) -> str | None:
    """A log line for an event, None for routine ones not worth a line."""
    event = record['event']
    if event in _QUIET_EVENTS:
        return None
    who = record.get('worker', 'supervisor')
    detail = record.get('reason') or ''
    if event == 'start':
        detail = f'graph {record["instance"]} on {record["terrain"]} (seed {record["seed"]})'
    elif event == 'stop':
        detail = (
            f'graph {record["instance"]} gone after {record["teardown_s"]:.1f} s'
            f' ({" -> ".join(record["signals"]) or "no signal"}),'
            f' {record["footholds"]} footholds'
        )
        holdouts = record.get('holdouts') or {}
        if holdouts:  # a node sat out the polite signal: name it, it is worth a look
            detail += '; needed ' + ', '.join(
                f'{sig} for {_names(procs)}' for sig, procs in holdouts.items()
            )
    elif event == 'restart':
        detail = f'after {record["cause"]} in {record["delay_s"]:g} s'
    elif event == 'shm_cleanup':
        detail = f'removed {record["removed"]} dead Fast DDS files from /dev/shm'
    elif event == 'partials_removed':
        detail = (
            f'removed {record["files"]} hidden files of lost runs'
            f' ({megabytes(record["bytes"])}): {record.get("reason", "")}'
        )
    if record.get('node'):  # --backend ray: say where it happened
        detail = f'{detail}; node {record["node"]}' if detail else f'node {record["node"]}'
    return f'{who} {event}: {detail}'.rstrip(': ')


class ProgressView:
    """on_tick callback showing workers and totals; use as a context manager."""

    def __init__(self, console: Console, duration_s: float | None) -> None:
        """Live table on a terminal, a line per minute otherwise."""
        self.console = console
        self.duration_s = duration_s
        self._live: Live | None = None
        self._last_refresh = float('-inf')

    def __enter__(self) -> Self:
        """Start the live display (no refresh thread: the supervisor stays single-threaded)."""
        if self.console.is_terminal:
            self._live = Live(console=self.console, auto_refresh=False, transient=False)
            self._live.start()
        return self

    def __exit__(self, *exc: object) -> None:
        """Stop the live display."""
        if self._live is not None:
            self._live.stop()
            self._live = None

    def __call__(self, supervisor: Supervisor, now: float) -> None:
        """Refresh at most every REFRESH_S (PLAIN_PROGRESS_INTERVAL_S without a terminal)."""
        interval_s = REFRESH_S if self._live is not None else PLAIN_PROGRESS_INTERVAL_S
        if now - self._last_refresh < interval_s and not supervisor.done:
            return
        self._last_refresh = now
        if self._live is not None:
            self._live.update(self.render(supervisor, now), refresh=True)
        else:
            self.console.print(self.totals_line(supervisor, now), highlight=False)

    def totals_line(self, supervisor: Supervisor, now: float) -> str:
        """Footholds, runs, restarts, rate and time in one line."""
        totals = supervisor.totals()
        elapsed_s = supervisor.elapsed_s(now)
        rate = totals.footholds / elapsed_s * SECONDS_PER_HOUR if elapsed_s > 0 else 0.0
        budget = f' of {format_duration(self.duration_s)}' if self.duration_s else ''
        per_node = getattr(supervisor, 'footholds_per_node', None)
        nodes = ''
        if per_node is not None:  # --backend ray: footholds landed at the driver, by node
            nodes = '; landed by node: ' + (
                ', '.join(f'{node} {count}' for node, count in per_node().items()) or 'none yet'
            )
        return (
            f'{totals.footholds} footholds, {totals.runs_completed} runs,'
            f' {sum(totals.restarts.values())} restarts, {rate:.0f} footholds/h,'
            f' {format_duration(elapsed_s)}{budget}{nodes}'
        )

    def render(self, supervisor: Supervisor, now: float) -> Table:
        """One row per worker, totals in the caption."""
        table = Table(title='Foothold collection', caption=self.totals_line(supervisor, now))
        with_node = any(hasattr(worker, 'node') for worker in supervisor.workers)
        if with_node:
            table.add_column('node')
        for column in (
            'worker',
            'domain',
            'state',
            'graph',
            'terrain',
            'uptime',
            'runs',
            'footholds',
            'restarts',
            'last event',
        ):
            table.add_column(column)
        for worker in supervisor.workers:
            stats = worker.live_stats()
            terrain = worker.launch.terrain.terrain_id if worker.launch else '-'
            style = STATE_STYLES.get(worker.state, '')
            node = [getattr(worker, 'node', None) or '-'] if with_node else []
            table.add_row(
                *node,
                worker.worker_id,
                str(worker.setup.domain_id),
                f'[{style}]{worker.state.value}[/]',
                str(worker.instance),
                terrain,
                format_duration(worker.uptime_s(now)),
                str(stats.runs_completed),
                str(stats.footholds),
                str(sum(stats.restarts.values())),
                (worker.last_reason or '')[:60],
            )
        return table
