"""The campaign main loop: N workers, each with its own ROS_DOMAIN_ID, /dev/shm hygiene."""

from __future__ import annotations

import contextlib
import signal
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from foothold_msgs_py.disk_full import is_disk_full
from process_supervisor.campaign import RECORDINGS_DIR, Campaign, iso_time
from process_supervisor.config import SupervisorConfig
from process_supervisor.cpu_accounting import own_cpu_s
from process_supervisor.disk import disk_use, remove_partials
from process_supervisor.domain_lease import lease_domains
from process_supervisor.graph import GraphBuilder, graph_environment
from process_supervisor.process_group import (
    DEFAULT_PARENT_DEATH_SIGNAL,
    end_processes,
    find_marked_processes,
)
from process_supervisor.run_plan import RunPlan
from process_supervisor.shm_cleanup import ShmCleanupReport, clean_dead_shm_files
from process_supervisor.states import WorkerState
from process_supervisor.summary import campaign_summary
from process_supervisor.terrain_choice import TerrainChooser, TerrainFile
from process_supervisor.worker import MARKER_ENV, Worker, WorkerSetup, WorkerStats

# Orphans of a dead supervisor get SIGTERM, then SIGKILL after this long.
ORPHAN_TERM_TIMEOUT_S = 5.0
# Files listed in one shm_cleanup event at most (the count is always complete).
SHM_EVENT_MAX_FILES = 20
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
# While a graph is being torn down the loop ticks this much faster, so restarts come sooner.
STOPPING_TICK_DIVISOR = 5

OnTick = Callable[['Supervisor', float], None]


class Supervisor:
    """Programmatic API of a campaign: start(), tick()/run_for(), events, stop()."""

    def __init__(
        self,
        campaign: Campaign,
        config: SupervisorConfig,
        terrains: Sequence[TerrainFile],
        *,
        terrain_dir: Path,
        graph_builder: GraphBuilder,
        dds_profile: Path | None = None,
        base_env: Mapping[str, str] | None = None,
        parent_death_signal: Any = DEFAULT_PARENT_DEATH_SIGNAL,
    ) -> None:
        """Set up the workers; nothing runs before start()."""
        self.campaign = campaign
        self.config = config
        self.terrains = list(terrains)
        self.terrain_dir = Path(terrain_dir)
        earlier_picks = sum(
            1 for e in campaign.previous_events() if e['event'] == 'terrain_chosen'
        )
        self.chooser = TerrainChooser(
            self.terrains,
            config.terrain_order,
            seed=config.seed,
            session=campaign.session,
            start_index=earlier_picks,
        )
        self.runs = (
            None
            if config.runs is None
            else RunPlan(
                config.runs,
                config.seed,
                self.terrains,
                config.terrain_order,
                campaign.folder / RECORDINGS_DIR,
                config.runs_per_graph,
            )
        )
        # A builder may say how to read what its recorder writes (stand-ins write plain JSON).
        self.recording_reader = getattr(graph_builder, 'read_recording', None)
        # Held for the whole session: another campaign or a test run on this machine then
        # picks other domains instead of talking to these graphs.
        self._domain_leases = lease_domains(config.workers, config.domain_id_base)
        self.workers = [
            self._make_worker(i, graph_builder, dds_profile, base_env, parent_death_signal)
            for i in range(config.workers)
        ]
        self.started = False
        self.finished = False
        self.stop_requested = False
        self.stop_reason: str | None = None
        self.summary: dict[str, Any] | None = None
        self._start_mono = 0.0
        self._start_cpu_s = 0.0
        self._next_shm_cleanup: float | None = None
        self._last_periodic_cleanup = 0.0
        self.disk_full: str | None = None  # why the campaign stopped on a full disk

    def _make_worker(
        self,
        index: int,
        builder: GraphBuilder,
        dds_profile: Path | None,
        base_env: Mapping[str, str] | None,
        death_signal: Any,
    ) -> Worker:
        """Worker index with domain base + index and its own folders."""
        worker_id = self.campaign.worker_id(index)
        domain_id = self._domain_leases[index].domain_id
        setup = WorkerSetup(
            index=index,
            worker_id=worker_id,
            domain_id=domain_id,
            worker_dir=self.campaign.worker_dir(worker_id),
            recordings_dir=self.campaign.recordings_dir(worker_id),
            terrain_dir=self.terrain_dir,
            campaign_seed=self.config.seed,
            session=self.campaign.session,
            marker_prefix=self.campaign.campaign_id,
        )
        env = graph_environment(domain_id, dds_profile=dds_profile, base_env=base_env)
        return Worker(
            setup,
            self.config.worker,
            build_graph=builder,
            environment=env,
            terrains=self.chooser,
            events=self.events,
            on_graph_gone=self._schedule_shm_cleanup,
            parent_death_signal=death_signal,
            runs=self.runs,
            lockstep=self.config.lockstep,
        )

    # ----- API --------------------------------------------------------------------------
    @property
    def events(self):
        """The campaign's EventLog (in-memory records: events.records / of_kind())."""
        return self.campaign.events

    @property
    def done(self) -> bool:
        """True when no worker has or will have a graph."""
        return all(worker.done for worker in self.workers)

    def start(self, now: float | None = None) -> None:
        """Kill orphans of an earlier dead session, clean /dev/shm, start every worker."""
        now = time.monotonic() if now is None else now
        self._start_mono = self._last_periodic_cleanup = now
        self._start_cpu_s = own_cpu_s()
        self._kill_orphans()
        self._remove_earlier_partials()
        self.events.emit(
            'session_start',
            campaign=str(self.campaign.folder),
            config=self.config.to_json(),
            terrain_dir=str(self.terrain_dir),
            terrains=[t.terrain_id for t in self.terrains],
            workers={w.worker_id: w.setup.domain_id for w in self.workers},
        )
        self.campaign.update_session(
            config=self.config.to_json(), terrains=[str(t.png) for t in self.terrains]
        )
        self._clean_shm('session start')
        self.started = True
        for worker in self.workers:
            worker.start(now)

    def tick(self, now: float | None = None) -> None:
        """Advance every worker once and run /dev/shm cleanup when due."""
        now = time.monotonic() if now is None else now
        for worker in self.workers:
            worker.tick(now)
            if worker.disk_full is not None and self.disk_full is None:
                # The other graphs write to the same disk: stop them all, restart none.
                self.disk_full = worker.disk_full
                self.request_stop(f'disk full: {worker.disk_full}')
        due = self._next_shm_cleanup is not None and now >= self._next_shm_cleanup
        periodic = now - self._last_periodic_cleanup >= self.config.shm_cleanup_interval_s
        if due or periodic:
            self._next_shm_cleanup = None
            self._last_periodic_cleanup = now
            self._clean_shm('after teardown' if due else 'periodic')

    def request_stop(self, reason: str = 'stop requested', *, force: bool = False) -> None:
        """Ask every worker to stop (graphs get SIGINT first; force: SIGKILL now)."""
        if not self.stop_requested:
            self.stop_reason = reason
        self.stop_requested = True
        for worker in self.workers:
            worker.request_stop(force=force)

    def run_for(self, duration_s: float | None, *, on_tick: OnTick | None = None) -> str:
        """Tick until duration_s passed, a stop is requested or all workers are done; why."""
        start = time.monotonic()
        while True:
            now = time.monotonic()
            self.tick(now)
            if on_tick is not None:
                on_tick(self, now)
            if self.stop_requested:
                return self.stop_reason or 'stop requested'
            if self.done:
                return 'all workers stopped or failed'
            if duration_s is not None and now - start >= duration_s:
                return 'duration reached'
            if any(worker.state is WorkerState.STOPPING for worker in self.workers):
                interval_s = self.config.tick_interval_s / STOPPING_TICK_DIVISOR
            else:
                interval_s = self.config.tick_interval_s
            time.sleep(max(0.0, interval_s - (time.monotonic() - now)))

    def stop(
        self, reason: str = 'stop requested', *, on_tick: OnTick | None = None
    ) -> dict[str, Any]:
        """Stop every graph (escalating), clean /dev/shm, write and return the summary."""
        if self.finished:
            assert self.summary is not None
            return self.summary
        self.request_stop(reason)
        while not self.done:
            now = time.monotonic()
            self.tick(now)
            if on_tick is not None:
                on_tick(self, now)
            time.sleep(self.config.tick_interval_s / STOPPING_TICK_DIVISOR)
        if on_tick is not None:
            on_tick(self, time.monotonic())
        if self.disk_full is not None:
            for worker in self.workers:  # a graph killed by the escalation left its own
                worker.remove_partials()
        if self._clean_shm('session end').too_young:
            # Files of the graphs just stopped are removable once older than the minimum age.
            time.sleep(self.config.shm_min_age_s)
            self._clean_shm('session end')
        totals = self.totals()
        numbered = (
            {}
            if self.runs is None
            else {
                'numbered_runs_done': len(self.runs.completed()),
                'numbered_runs': self.runs.runs,
            }
        )
        self.events.emit(
            'session_end',
            reason=reason,
            footholds=totals.footholds,
            runs_completed=totals.runs_completed,
            restarts=dict(totals.restarts),
            cpu_s=round(own_cpu_s() - self._start_cpu_s, 3),  # the supervisor's own, this session
            **numbered,
        )
        self.summary = campaign_summary(self.campaign.folder, self.recording_reader)
        try:
            self.campaign.write_summary(self.summary)
            self.campaign.update_info(disk=disk_use(self.summary))
            self.campaign.update_session(ended=iso_time(time.time()), end_reason=reason)
        except OSError as err:
            if not is_disk_full(err):
                raise
            # Derived from events.jsonl: the next session end writes it again.
            print(
                f'warning: summary.json not written ({err.strerror}); the next session of this'
                ' campaign writes it',
                file=sys.stderr,
            )
        for lease in self._domain_leases:
            lease.release()
        self.finished = True
        return self.summary

    def totals(self) -> WorkerStats:
        """Totals of this session over all workers, graphs running now included."""
        total = WorkerStats(restarts=Counter())
        for worker in self.workers:
            stats = worker.live_stats()
            for name in (
                'graphs_started',
                'runs_started',
                'runs_completed',
                'footholds',
                'recordings',
                'sim_time_s',
                'graph_uptime_s',
            ):
                setattr(total, name, getattr(total, name) + getattr(stats, name))
            total.restarts.update(stats.restarts)
        return total

    @property
    def partial_bytes_removed(self) -> int:
        """Bytes the hidden files of runs lost to a full disk held, this session.

        The recorder removes its own at once; what it held is the size last seen.
        """
        return sum(
            max(worker.partial_bytes_removed, worker.lost_partial_bytes) for worker in self.workers
        )

    def elapsed_s(self, now: float | None = None) -> float:
        """Seconds since start()."""
        return (time.monotonic() if now is None else now) - self._start_mono

    # ----- internals --------------------------------------------------------------------
    def _schedule_shm_cleanup(self, now: float) -> None:
        """A graph is gone: clean its shared memory once its files are old enough."""
        at = now + self.config.shm_min_age_s + self.config.tick_interval_s
        self._next_shm_cleanup = min(at, self._next_shm_cleanup or at)

    def _clean_shm(self, why: str) -> ShmCleanupReport:
        """Remove Fast DDS files of dead processes; log what went."""
        report = clean_dead_shm_files(self.config.shm_dir, min_age_s=self.config.shm_min_age_s)
        if report.removed_files or report.errors:
            self.events.emit(
                'shm_cleanup',
                why=why,
                removed=len(report.removed_files),
                files=report.removed_files[:SHM_EVENT_MAX_FILES],
                in_use=len(report.in_use),
                errors=report.errors,
            )
        return report

    def _remove_earlier_partials(self) -> None:
        """Hidden files of runs lost in earlier sessions (no graph of theirs is left): remove."""
        root = self.campaign.folder / RECORDINGS_DIR
        mine = f'{self.campaign.session_id}-'
        folders = [d for d in sorted(root.glob('*')) if d.is_dir() and not d.name.startswith(mine)]
        removed = remove_partials(folders)
        if removed.files or removed.errors:
            self.events.emit(
                'partials_removed',
                files=len(removed.files),
                bytes=removed.bytes,
                errors=removed.errors,
                reason='left by runs lost in earlier sessions',
            )

    def _kill_orphans(self) -> None:
        """Graph processes of this campaign left by a supervisor that died: stop them."""
        orphans = find_marked_processes(MARKER_ENV, f'{self.campaign.campaign_id}:')
        if not orphans:
            return
        pids = [proc.pid for proc in orphans]
        alive = end_processes(orphans, ORPHAN_TERM_TIMEOUT_S)
        self.events.emit(
            'orphans_killed',
            pids=pids,
            killed=[p.pid for p in alive],
            reason='graph processes of an earlier session of this campaign',
        )


@contextlib.contextmanager
def stop_on_signals(
    supervisor: Supervisor, announce: Callable[[str], None] | None = None
) -> Iterator[None]:
    """SIGINT/SIGTERM/SIGHUP: first one stops cleanly, a second one kills the graphs.

    SIGINT is handled even if inherited as ignored (a supervisor started with `&` by a
    script), so `kill -INT` stops it cleanly; an ignored SIGHUP (nohup) stays ignored.
    """

    def handler(signum: int, frame: Any) -> None:
        name = signal.Signals(signum).name
        if supervisor.stop_requested:
            if announce:
                announce(f'{name} again: killing the graphs now (SIGKILL)')
            supervisor.request_stop(force=True)
            return
        if announce:
            announce(
                f'{name}: stopping; graphs get SIGINT so runs in progress close properly'
                ' (send it again to kill at once)'
            )
        supervisor.request_stop(f'{name} received')

    # nohup ignores SIGHUP so that a campaign outlives its terminal: keep it ignored then.
    wanted = [
        sig
        for sig in STOP_SIGNALS
        if not (sig is signal.SIGHUP and signal.getsignal(sig) is signal.SIG_IGN)
    ]
    previous = {sig: signal.signal(sig, handler) for sig in wanted}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
