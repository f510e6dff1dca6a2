"""One worker: one ROS graph at a time and its state machine, driven by tick(now).

`now` is a monotonic time in seconds passed in by the caller, so tests drive the machine with
real child processes and short timeouts, and nothing in here sleeps.
"""

from __future__ import annotations

import os
import time
from collections import Counter, deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum
from pathlib import Path
from typing import Any

from foothold_msgs_py.cpu_split import parse_cpu_split
from foothold_msgs_py.disk_full import DISK_FULL_EXIT_CODE
from process_supervisor.campaign import EventLog
from process_supervisor.config import RestartPolicy, WorkerConfig, format_duration
from process_supervisor.cpu_accounting import GraphCpu
from process_supervisor.disk import disk_looks_full, free_bytes, megabytes, remove_partials
from process_supervisor.exit_report import describe_exit
from process_supervisor.graph import GraphBuilder, GraphLaunch
from process_supervisor.graph_process import COMPOSED_GRAPH
from process_supervisor.liveness import LivenessMonitor, stuck_processes
from process_supervisor.process_group import (
    DEFAULT_PARENT_DEATH_SIGNAL,
    ExitInfo,
    ProcessGroup,
    Teardown,
)
from process_supervisor.run_plan import RunBatch, RunPlan
from process_supervisor.states import TERMINAL_STATES, WorkerState, check_transition
from process_supervisor.terrain_choice import TerrainChooser, TerrainPick, graph_seed

S = WorkerState
# Environment variable carried by every process of a graph (and inherited by its children):
# finds processes that left the process group, and orphans of a supervisor that died.
MARKER_ENV = 'FOOTHOLD_SUPERVISOR_GRAPH'
STATUS_FILE_NAME = 'status.json'
# Transitions remembered for display and tests.
HISTORY_LENGTH = 200
# The end of a graph's log read for the CPU split it logs at exit (the line is its last few).
LOG_TAIL_BYTES = 16 * 1024


class Cause(StrEnum):
    """Why a graph was stopped; also the event name of that stop's first event."""

    CRASH = 'crash'  # a process exited with an unexpected code or was killed by a signal
    EXIT = 'exit'  # a process exited with an expected code (the graph is incomplete anyway)
    HANG = 'hang'  # no progress for the hang timeout, or a process stopped (T)
    START_TIMEOUT = 'start_timeout'  # no status file within the start grace period
    SPAWN_ERROR = 'spawn_error'  # a command could not be started
    LIFETIME = 'lifetime'  # planned restart after the maximum graph lifetime
    RUNS_DONE = 'runs_done'  # planned restart: the graph did all the numbered runs it was given
    STOP = 'stop'  # stop requested (end of campaign, Ctrl-C, SIGTERM)
    DISK_FULL = 'disk_full'  # the recordings' file system is full: never restarted


@dataclass(frozen=True)
class WorkerSetup:
    """Where one worker runs and writes; fixed for its whole life."""

    index: int
    worker_id: str
    domain_id: int
    worker_dir: Path
    recordings_dir: Path
    terrain_dir: Path
    campaign_seed: int = 0
    session: int = 1
    marker_prefix: str = 'foothold'


@dataclass
class WorkerStats:
    """Totals over the finished graphs of one worker."""

    graphs_started: int = 0
    runs_started: int = 0
    runs_completed: int = 0
    footholds: int = 0
    recordings: int = 0
    sim_time_s: float = 0.0
    graph_uptime_s: float = 0.0
    restarts: Counter[str] = field(default_factory=Counter)


class Worker:
    """Runs one graph after the other: spawn, watch, tear down, back off, restart, give up."""

    def __init__(
        self,
        setup: WorkerSetup,
        config: WorkerConfig,
        *,
        build_graph: GraphBuilder,
        environment: Mapping[str, str],
        terrains: TerrainChooser,
        events: EventLog,
        on_graph_gone: Callable[[float], None] | None = None,
        parent_death_signal: Any = DEFAULT_PARENT_DEATH_SIGNAL,
        runs: RunPlan | None = None,
        lockstep: bool = True,
    ) -> None:
        """Nothing starts before start(now); `runs`: numbered runs instead of endless ones."""
        self.runs = runs
        self.lockstep = lockstep
        self.batch: RunBatch | None = None
        self.setup = setup
        self.config = config
        self.build_graph = build_graph
        self.environment = dict(environment)
        self.terrains = terrains
        self.events = events
        self.on_graph_gone = on_graph_gone
        self.parent_death_signal = parent_death_signal
        self.state = S.STOPPED
        self.history: deque[tuple[WorkerState, WorkerState]] = deque(maxlen=HISTORY_LENGTH)
        self.stats = WorkerStats()
        self.instance = 0
        self.consecutive_fast_failures = 0
        self.backoff_until: float | None = None
        self.launch: GraphLaunch | None = None
        self.last_reason: str | None = None
        self.graph: ProcessGroup | None = None
        self.monitor: LivenessMonitor | None = None
        self.cpu = GraphCpu()  # CPU seconds of the current graph's processes
        self._teardown: Teardown | None = None
        self._started_at = 0.0
        self._running_since: float | None = None
        self._stuck_since: dict[str, float] = {}
        self._stop_requested = False
        self._force = False
        self._after_stop = S.STOPPED
        self._stop_cause = Cause.STOP
        self._stop_reason = ''
        self._backoff_s = 0.0
        self.disk_full: str | None = None  # why, once a graph stopped on a full disk
        self.partial_bytes_removed = 0  # held by the hidden files removed after it
        self.lost_partial_bytes = 0  # held by the run in progress when the disk filled

    # ----- public API -------------------------------------------------------------------
    @property
    def worker_id(self) -> str:
        """'s001-w0'."""
        return self.setup.worker_id

    @property
    def done(self) -> bool:
        """True in STOPPED or FAILED: no graph and none coming."""
        return self.state in TERMINAL_STATES

    def start(self, now: float) -> None:
        """STOPPED or FAILED -> STARTING: choose a terrain and spawn a graph."""
        if self.state not in TERMINAL_STATES:
            return
        self.consecutive_fast_failures = 0
        self._stop_requested = self._force = False
        if self._claim_runs():
            self._launch_graph(now)

    def request_stop(self, *, force: bool = False) -> None:
        """Ask for a stop; tick() carries it out (force: SIGKILL without waiting)."""
        self._stop_requested = True
        self._force = self._force or force

    def remove_partials(self) -> int:
        """Remove the hidden files of this worker's lost runs (no graph is running); bytes."""
        removed = remove_partials([self.setup.recordings_dir])
        if removed.files or removed.errors:
            self._emit(
                'partials_removed',
                files=len(removed.files),
                bytes=removed.bytes,
                errors=removed.errors,
                reason='hidden files of the run in progress when the graph stopped',
            )
        self.partial_bytes_removed += removed.bytes
        return removed.bytes

    def graph_pids(self) -> dict[str, int]:
        """Pids of the current graph's live node processes (for fault injection and display)."""
        return self.graph.running_pids() if self.graph is not None else {}

    def uptime_s(self, now: float) -> float:
        """Seconds since the current graph was spawned (0 without one)."""
        return now - self._started_at if self.graph is not None else 0.0

    def live_stats(self) -> WorkerStats:
        """Totals including the graph running now."""
        stats = replace(self.stats, restarts=Counter(self.stats.restarts))
        status = self.monitor.status if self.monitor is not None else None
        if status is not None:
            stats.runs_started += status.runs_started
            stats.runs_completed += status.runs_completed
            stats.footholds += status.footholds_recorded
            stats.sim_time_s += status.sim_time_s
        return stats

    def tick(self, now: float) -> None:
        """Advance the state machine once; call it every tick_interval_s."""
        handler = {
            S.STARTING: self._tick_starting,
            S.RUNNING: self._tick_running,
            S.STOPPING: self._tick_stopping,
            S.BACKOFF: self._tick_backoff,
        }.get(self.state)
        if handler is not None:
            handler(now)

    # ----- states -----------------------------------------------------------------------
    def _tick_starting(self, now: float) -> None:
        """Wait for the simulation to run; fail on exit, stuck process or grace timeout."""
        if self._check_graph(now):
            return
        assert self.monitor is not None and self.launch is not None
        if self.monitor.ready:
            self._transition(S.RUNNING)
            self._running_since = now
            self.monitor.arm(now)
            ready_after_s = round(now - self._started_at, 3)
            # cpu_s: what the start (imports, terrain, physics set-up) cost the graph.
            cpu_s = self.cpu.totals()
            self._emit('running', instance=self.instance, ready_after_s=ready_after_s, cpu_s=cpu_s)
            return
        grace_s = self.config.start_grace_period_s
        if now - self._started_at >= grace_s:
            reason = (
                f'no valid status file {self.launch.status_file} within the start grace'
                f' period of {grace_s:g} s'
            )
            if self.monitor.status is not None:
                reason = (
                    f'the simulation did not start within the start grace period of'
                    f' {grace_s:g} s (sim_time_s still {self.monitor.status.sim_time_s:g}'
                    f' in {self.launch.status_file})'
                )
            if self.monitor.last_error:
                reason += f' (last read error: {self.monitor.last_error})'
            self._fail(now, Cause.START_TIMEOUT, reason)

    def _tick_running(self, now: float) -> None:
        """Watch for exits, hangs and the maximum lifetime."""
        if self._check_graph(now):
            return
        assert self.monitor is not None
        reason = self.monitor.hang_reason(now)
        if reason is not None:
            self._fail(now, Cause.HANG, reason)
            return
        uptime_s = now - self._started_at
        if self._running_s(now) >= self.config.healthy_uptime_s:
            self.consecutive_fast_failures = 0
        lifetime_s = self.config.max_graph_lifetime_s
        if lifetime_s is not None and uptime_s >= lifetime_s:
            reason = f'maximum graph lifetime of {format_duration(lifetime_s)} reached'
            self._emit(
                'lifetime', instance=self.instance, reason=reason, uptime_s=round(uptime_s, 3)
            )
            self.consecutive_fast_failures = 0
            self._begin_stop(now, Cause.LIFETIME, reason, after=S.STARTING)
            return
        if (
            self.batch is not None
            and self.runs is not None
            and self.runs.batch_done(self.batch, self.setup.recordings_dir)
        ):
            reason = f'all {len(self.batch.indices)} numbered runs of the graph are recorded'
            self.consecutive_fast_failures = 0
            self._begin_stop(now, Cause.RUNS_DONE, reason, after=S.STARTING)

    def _tick_stopping(self, now: float) -> None:
        """Escalate the teardown; once the graph is gone, go where the stop was headed."""
        if self._stop_requested and self._after_stop in (S.BACKOFF, S.STARTING):
            self._after_stop = S.STOPPED
        if self._teardown is not None:
            if self.graph is not None:
                self.cpu.sample(self.graph.running_pids())  # before the teardown reaps them
            if self._force:
                self._teardown.force(now)
            if not self._teardown.step(now):
                return
        self._finish_graph(now)
        after, cause = self._after_stop, self._stop_cause
        if after in (S.BACKOFF, S.STARTING):
            self.stats.restarts[cause.value] += 1
            self._emit(
                'restart',
                cause=cause.value,
                reason=self._stop_reason,
                delay_s=round(self._backoff_s, 3),
                consecutive_fast_failures=self.consecutive_fast_failures,
            )
        if after is S.BACKOFF:
            self.backoff_until = now + self._backoff_s
            self._transition(S.BACKOFF)
        elif after is S.STARTING:
            if self._claim_runs():
                self._launch_graph(now)
            else:
                self._transition(S.STOPPED)
        elif after is S.FAILED:
            self._transition(S.FAILED)
            reason = (
                f'{self.consecutive_fast_failures} fast consecutive failures (limit'
                f' {self.config.max_fast_failures}); last: {self._stop_reason}'
            )
            self._emit(
                'failed',
                reason=self.disk_full or reason,
                consecutive_fast_failures=self.consecutive_fast_failures,
            )
        else:
            self._transition(S.STOPPED)

    def _tick_backoff(self, now: float) -> None:
        """Wait out the back-off delay, unless a stop is requested."""
        if self._stop_requested:
            self._transition(S.STOPPED)
            return
        if self.backoff_until is not None and now >= self.backoff_until:
            if self._claim_runs():
                self._launch_graph(now)
            else:
                self._transition(S.STOPPED)

    # ----- helpers ----------------------------------------------------------------------
    def _transition(self, target: WorkerState) -> None:
        """Change state through the transition table."""
        check_transition(self.state, target)
        self.history.append((self.state, target))
        self.state = target

    def _emit(self, event: str, **fields: Any) -> None:
        """One event of this worker."""
        self.events.emit(event, worker=self.worker_id, **fields)

    def _claim_runs(self) -> bool:
        """Numbered runs: claim the next graph's batch; False when none is left to do."""
        if self.runs is None:
            return True
        self.batch = self.runs.claim()
        if self.batch is None:
            self._emit('runs_exhausted', reason='every numbered run is recorded or claimed')
        return self.batch is not None

    def _launch_graph(self, now: float) -> None:
        """-> STARTING: choose the terrain and seed, spawn the graph's process group."""
        self._transition(S.STARTING)
        self.graph = None
        self.instance += 1
        self._started_at = now
        self._running_since = None
        self._stuck_since = {}
        self.backoff_until = None
        self.cpu = GraphCpu()
        setup = self.setup
        pick = self.terrains.choose()
        seed = graph_seed(setup.campaign_seed, setup.session, setup.index, self.instance)
        runs = ''
        if self.batch is not None:
            # Placements come from (campaign seed, run index): the campaign seed goes as is.
            pick = TerrainPick(self.batch.terrain, pick.pick_index, pick.order)
            seed, runs = setup.campaign_seed, self.batch.as_parameter()
        graph_dir = setup.worker_dir / f'graph-{self.instance:04d}'
        graph_dir.mkdir(parents=True, exist_ok=True)
        setup.recordings_dir.mkdir(parents=True, exist_ok=True)
        self.launch = GraphLaunch(
            worker_id=setup.worker_id,
            worker_index=setup.index,
            instance=self.instance,
            domain_id=setup.domain_id,
            terrain=pick.terrain,
            terrain_dir=setup.terrain_dir,
            seed=seed,
            graph_dir=graph_dir,
            status_file=graph_dir / STATUS_FILE_NAME,
            recordings_dir=setup.recordings_dir,
            runs=runs,
            lockstep=self.lockstep,
        )
        self._emit(
            'terrain_chosen',
            instance=self.instance,
            terrain=pick.terrain.terrain_id,
            terrain_file=str(pick.terrain.png),
            order=pick.order.value,
            pick=pick.pick_index,
            seed=seed,
            runs=runs,
        )
        self.monitor = LivenessMonitor(
            self.launch.status_file,
            setup.recordings_dir,
            self.config,
            spawned_wall=time.time(),
            now=now,
        )
        marker = (MARKER_ENV, f'{setup.marker_prefix}:{setup.worker_id}:{self.instance:04d}')
        try:
            commands = list(self.build_graph(self.launch))
            self.graph = ProcessGroup(
                commands,
                env=self.environment,
                log_dir=graph_dir,
                cwd=graph_dir,
                marker=marker,
                parent_death_signal=self.parent_death_signal,
            )
            self.graph.spawn()
        except Exception as err:  # noqa: BLE001 - a broken builder or command must not kill us
            self._fail(now, Cause.SPAWN_ERROR, f'{type(err).__name__}: {err}')
            return
        self.stats.graphs_started += 1
        self._emit(
            'start',
            instance=self.instance,
            pids=self.graph.pids,
            pgid=self.graph.pgid,
            domain_id=setup.domain_id,
            terrain=pick.terrain.terrain_id,
            seed=seed,
            graph_dir=str(graph_dir),
        )

    def _logged_cpu_split(self) -> dict[str, Any]:
        """{'cpu_split': {...}} from a one-process graph's log (it logs it at exit), or {}."""
        if self.launch is None:
            return {}
        log = self.launch.graph_dir / f'{COMPOSED_GRAPH[0]}.log'
        try:
            with open(log, 'rb') as stream:
                stream.seek(max(stream.seek(0, os.SEEK_END) - LOG_TAIL_BYTES, 0))
                tail = stream.read().decode(errors='replace')
        except OSError:
            return {}
        split = parse_cpu_split(tail)
        return {} if split is None else {'cpu_split': split}

    def _running_s(self, now: float) -> float:
        """Seconds the current graph has been RUNNING (0 before)."""
        return 0.0 if self._running_since is None else now - self._running_since

    def _check_graph(self, now: float) -> bool:
        """Common checks of STARTING and RUNNING; True if a stop began."""
        if self._stop_requested:
            self._begin_stop(now, Cause.STOP, 'stop requested', after=S.STOPPED)
            return True
        assert self.graph is not None and self.monitor is not None
        self.cpu.sample(self.graph.running_pids())  # a zombie's final figure, before the reap
        exits = self.graph.poll()
        if exits:
            self._on_exits(now, exits)
            return True
        stuck = self._stuck_reason(now)
        if stuck is not None:
            self._fail(now, Cause.HANG, stuck)
            return True
        self.monitor.poll(now)
        return False

    def _stuck_reason(self, now: float) -> str | None:
        """A node process stopped (T) for stuck_process_timeout_s, as psutil sees it."""
        assert self.graph is not None
        pids = self.graph.running_pids()
        stuck = stuck_processes(pids)
        self._stuck_since = {n: t for n, t in self._stuck_since.items() if n in stuck}
        for name, status in stuck.items():
            since = self._stuck_since.setdefault(name, now)
            if now - since >= self.config.stuck_process_timeout_s:
                return (
                    f'{name} (pid {pids[name]}) has been in state {status!r} for'
                    f' {now - since:.1f} s'
                )
        return None

    def _on_exits(self, now: float, exits: list[ExitInfo]) -> None:
        """A node process ended: crash or expected exit, restart as the policy says."""
        expected = all(e.returncode in self.config.expected_exit_codes for e in exits)
        cause = Cause.EXIT if expected else Cause.CRASH
        reason = '; '.join(self._describe_exit(e) for e in exits)
        if self.state is S.STARTING:
            reason += ' during start'
        details = [
            {'name': e.name, 'pid': e.pid, 'returncode': e.returncode, 'signal': e.signal_name}
            for e in exits
        ]
        recordings = self.setup.recordings_dir
        if not expected and (
            any(e.returncode == DISK_FULL_EXIT_CODE for e in exits) or disk_looks_full(recordings)
        ):
            self._on_full_disk(now, reason, details)
            return
        policy = self.config.restart_policy
        restart = policy is RestartPolicy.ALWAYS or (
            policy is RestartPolicy.ON_FAILURE and not expected
        )
        self._fail(now, cause, reason, restart=restart, exits=details)

    def _on_full_disk(self, now: float, reason: str, exits: list[dict[str, Any]]) -> None:
        """The graph stopped on a full disk: no restart (it would fill the disk again)."""
        recordings = self.setup.recordings_dir
        try:
            free = f'{megabytes(free_bytes(recordings))} free'
        except OSError as err:
            free = f'free space unknown: {err.strerror or err}'
        self.disk_full = f'no space left on the device of {recordings} ({free})'
        if self.monitor is not None:  # what the run in progress held when last seen
            self.lost_partial_bytes += self.monitor.partial_bytes
        self._emit(
            Cause.DISK_FULL.value,
            instance=self.instance,
            reason=f'{self.disk_full}: {reason}',
            uptime_s=round(now - self._started_at, 3),
            exits=exits,
        )
        self._begin_stop(now, Cause.DISK_FULL, self.disk_full, after=S.FAILED)

    def _describe_exit(self, exit_info: ExitInfo) -> str:
        """An exit with the node's last log line and log path (crashes only)."""
        if exit_info.returncode in self.config.expected_exit_codes or self.launch is None:
            return exit_info.describe()
        return describe_exit(exit_info.describe(), self.launch.graph_dir / f'{exit_info.name}.log')

    def _fail(
        self, now: float, cause: Cause, reason: str, *, restart: bool | None = None, **fields: Any
    ) -> None:
        """Count the failure, log it, and tear down towards BACKOFF, STOPPED or FAILED."""
        if restart is None:
            restart = self.config.restart_policy is not RestartPolicy.NEVER
        uptime_s = now - self._started_at
        # Fast: the graph never became RUNNING, or failed soon after (a start problem).
        fast = self._running_since is None or self._running_s(now) < self.config.healthy_uptime_s
        self.consecutive_fast_failures = self.consecutive_fast_failures + 1 if fast else 0
        self._emit(
            cause.value,
            instance=self.instance,
            reason=reason,
            uptime_s=round(uptime_s, 3),
            fast=fast,
            consecutive_fast_failures=self.consecutive_fast_failures,
            **fields,
        )
        delay_s = 0.0
        if self.consecutive_fast_failures >= self.config.max_fast_failures:
            after = S.FAILED
        elif restart:
            after = S.BACKOFF
            delay_s = self.config.backoff.delay_s(self.consecutive_fast_failures)
        else:
            after = S.STOPPED
        self._begin_stop(now, cause, reason, after=after, backoff_s=delay_s)

    def _begin_stop(
        self, now: float, cause: Cause, reason: str, *, after: WorkerState, backoff_s: float = 0.0
    ) -> None:
        """-> STOPPING: first signal of the escalation goes out now."""
        self._transition(S.STOPPING)
        self._after_stop, self._stop_cause = after, cause
        self._stop_reason, self._backoff_s = reason, backoff_s
        self.last_reason = reason
        self._teardown = Teardown(self.graph, self.config.stop, now) if self.graph else None

    def _finish_graph(self, now: float) -> None:
        """The graph is gone: add its numbers, log the stop, free its resources."""
        monitor, teardown = self.monitor, self._teardown
        status = None
        if monitor is not None:
            monitor.poll(now)
            status = monitor.status
        uptime_s = now - self._started_at
        stats = self.stats
        stats.graph_uptime_s += uptime_s
        if status is not None:
            stats.runs_started += status.runs_started
            stats.runs_completed += status.runs_completed
            stats.footholds += status.footholds_recorded
            stats.sim_time_s += status.sim_time_s
        new_recordings = monitor.new_recordings if monitor is not None else 0
        stats.recordings += new_recordings
        result = teardown.result if teardown is not None else None
        self._emit(
            'stop',
            instance=self.instance,
            cause=self._stop_cause.value,
            reason=self._stop_reason,
            uptime_s=round(uptime_s, 3),
            signals=result.signals if result else [],
            holdouts=result.holdouts if result else {},
            teardown_s=round(result.duration_s, 3) if result else 0.0,
            exits=[
                {'name': e.name, 'pid': e.pid, 'returncode': e.returncode}
                for e in (result.exits if result else [])
            ],
            survivors=result.survivors if result else [],
            runs_started=status.runs_started if status else 0,
            runs_completed=status.runs_completed if status else 0,
            footholds=status.footholds_recorded if status else 0,
            sim_time_s=round(status.sim_time_s, 3) if status else 0.0,
            recordings=new_recordings,
            status_read_errors=monitor.read_errors if monitor else 0,
            cpu_s=self.cpu.totals(),
            **self._logged_cpu_split(),
        )
        self.graph, self.monitor, self._teardown = None, None, None
        if self._stop_cause is Cause.DISK_FULL:
            self.remove_partials()
        if self.batch is not None and self.runs is not None:
            self.runs.release(self.batch)  # unfinished runs go to the next graph
            self.batch = None
        if self.on_graph_gone is not None:
            self.on_graph_gone(now)
