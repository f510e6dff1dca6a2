"""One worker slot as a Ray actor: a local Worker on its node, its runs staged for the driver.

The actor does on its node what `foothold collect` does locally for one worker: it leases a
ROS_DOMAIN_ID on that node, kills graph processes an earlier incarnation of the slot left,
cleans dead Fast DDS files, builds the graph's environment explicitly (a Ray worker does not
inherit the driver's shell) and ticks a `Worker` whenever the driver polls it. The graph
writes into a staging folder on the node; the driver fetches each finished run through the
object store and acknowledges it, and only then is the staged copy removed.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import sys
import tempfile
import time
from collections import deque
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from process_supervisor.config import TerrainOrder, WorkerConfig
from process_supervisor.domain_lease import lease_domains
from process_supervisor.graph import GraphBuilder, graph_environment, sourced_environment
from process_supervisor.process_group import end_processes, find_marked_processes
from process_supervisor.run_transfer import (
    DEFAULT_CHUNK_BYTES,
    RunOffer,
    ShippedFile,
    discard_run,
    finished_runs,
    land_file,
    offer_run,
)
from process_supervisor.shm_cleanup import clean_dead_shm_files
from process_supervisor.terrain_choice import TerrainFile, TerrainPick
from process_supervisor.terrains import find_terrains
from process_supervisor.worker import MARKER_ENV, Worker, WorkerSetup

DEFAULT_STAGE_ROOT = Path(tempfile.gettempdir()) / 'foothold_ray'
# Runs offered and not yet acknowledged, per slot: bounds what sits in the object store.
MAX_OFFERED_RUNS = 4
ORPHAN_TERM_TIMEOUT_S = 5.0
# Bounded wait for the graph to go when the driver shuts the actor down.
SHUTDOWN_TICK_S = 0.05
SHUTDOWN_TIMEOUT_S = 30.0
NODE_ID_CHARS = 8
# A Ray worker blocks SIGINT and ignores SIGCHLD; children inherit both through fork and
# exec, so the nodes would sit out the polite SIGINT and exits would read as code 0.
_UNBLOCKED_FOR_GRAPHS = frozenset({signal.SIGINT})


@dataclass(frozen=True)
class TerrainShipment:
    """A terrain travelling to the nodes: its id and its .png and .json files."""

    terrain_id: str
    png: ShippedFile
    sidecar: ShippedFile


@dataclass(frozen=True)
class SlotSpec:
    """What one slot's actor needs; the same for every incarnation of the slot."""

    campaign_id: str
    session: int
    index: int
    worker_id: str
    campaign_seed: int
    domain_id_base: int
    worker_config: WorkerConfig
    graph_builder: GraphBuilder
    dds_profile: ShippedFile
    # Shipped terrains (checked by sha256), or None to read shared_terrain_dir on every node.
    terrains: tuple[TerrainShipment, ...] | None
    terrain_set_sha256: str
    shared_terrain_dir: Path | None = None
    # colcon install sourced into the graph's environment; None: stand-in graphs need nothing.
    install_dir: Path | None = None
    shm_dir: Path = Path('/dev/shm')
    shm_min_age_s: float = 2.0
    stage_root: Path = DEFAULT_STAGE_ROOT
    chunk_bytes: int = DEFAULT_CHUNK_BYTES
    explore_radius_m: float = 0.0  # the simulators' explore_radius_m (--explore-radius-m)


@dataclass(frozen=True)
class PollRequest:
    """The driver's word to a slot at each poll."""

    picks: tuple[tuple[str, int], ...] = ()  # (terrain_id, pick index) for coming starts
    acked: tuple[str, ...] = ()  # runs the driver has under their final names
    rejected: tuple[str, ...] = ()  # runs the driver refused: kept aside on the node
    stop: bool = False
    force: bool = False
    instances_before: int = 0  # graphs the slot started in earlier incarnations


@dataclass
class SlotReport:
    """What a slot tells the driver after each poll."""

    incarnation: str
    node: str
    node_ip: str
    pid: int
    domain_id: int
    state: str
    instance: int
    terrain_id: str | None
    uptime_s: float
    last_reason: str | None
    live_stats: dict[str, Any]
    finished_stats: dict[str, Any]
    picks_queued: int
    events: list[dict[str, Any]] = field(default_factory=list)
    offers: list[RunOffer] = field(default_factory=list)
    graph_pids: dict[str, int] = field(default_factory=dict)


class EventQueue:
    """Collects the Worker's events until the driver drains them into the campaign log."""

    def __init__(self) -> None:
        self.pending: list[dict[str, Any]] = []

    def emit(self, event: str, *, worker: str | None = None, **fields: Any) -> dict[str, Any]:
        """Same signature as EventLog.emit; the driver adds time, session and node."""
        record = {'event': event, 'worker': worker, 'node_time': round(time.time(), 3), **fields}
        self.pending.append(record)
        return record

    def drain(self) -> list[dict[str, Any]]:
        """The events since the last drain."""
        records, self.pending = self.pending, []
        return records


class QueuedPicks:
    """Terrain chooser fed by the driver, so the rotation spans all nodes as it does locally."""

    def __init__(self, terrains: dict[str, TerrainFile], order: TerrainOrder) -> None:
        self.terrains = terrains
        self.order = order
        self.queue: deque[tuple[str, int]] = deque()
        self._fallback = 0

    def choose(self) -> TerrainPick:
        """The driver's next pick (a local round-robin one if none arrived yet)."""
        if self.queue:
            terrain_id, index = self.queue.popleft()
        else:
            ids = sorted(self.terrains)
            terrain_id, index = ids[self._fallback % len(ids)], -1
            self._fallback += 1
        return TerrainPick(self.terrains[terrain_id], index, self.order)


def node_name(node_id: str) -> str:
    """'host/1a2b3c4d': readable, and unique when several Ray nodes share one host."""
    return f'{socket.gethostname()}/{node_id[:NODE_ID_CHARS]}'


def venv_environment(base: dict[str, str]) -> dict[str, str]:
    """base with this interpreter's venv active, as env.sh does (the ROS wheels live there)."""
    env = dict(base)
    prefix = sys.prefix
    if prefix != sys.base_prefix:
        env['VIRTUAL_ENV'] = prefix
        env['PATH'] = os.pathsep.join([str(Path(prefix) / 'bin'), env.get('PATH', '')])
        for name in ('AMENT_PREFIX_PATH', 'CMAKE_PREFIX_PATH'):
            parts = [p for p in env.get(name, '').split(os.pathsep) if p and p != prefix]
            env[name] = os.pathsep.join([prefix, *parts])
    return env


class SlotActor:
    """Wrapped with ray.remote by ray_backend; plain class so its parts stay testable."""

    def __init__(self, spec: SlotSpec, order: TerrainOrder) -> None:
        """Set up on this node: orphans, shm, domain lease, terrains, environment."""
        import ray

        restore_child_signals()
        self._ray = ray
        self.spec = spec
        self.incarnation = f'{os.getpid()}-{time.time_ns()}'
        node_id = ray.get_runtime_context().get_node_id()
        self.node = node_name(node_id)
        self.node_ip = ray.util.get_node_ip_address()
        self.events = EventQueue()
        self.slot_dir = spec.stage_root / spec.campaign_id / spec.worker_id
        self.recordings_dir = self.slot_dir / 'recordings'
        self.recordings_dir.mkdir(parents=True, exist_ok=True)
        self._kill_orphans()
        self._clean_shm('actor start')
        self._lease = lease_domains(1, spec.domain_id_base + spec.index)[0]
        terrain_dir, terrains = self._terrains()
        profile_dir = spec.stage_root / 'dds' / spec.dds_profile.sha256[:16]
        profile = land_file(spec.dds_profile, profile_dir, ray.get)
        base_env = venv_environment(dict(os.environ))
        if spec.install_dir is not None:
            base_env = sourced_environment(spec.install_dir, base_env)
        env = graph_environment(self._lease.domain_id, dds_profile=profile, base_env=base_env)
        self.picks = QueuedPicks(terrains, order)
        setup = WorkerSetup(
            index=spec.index,
            worker_id=spec.worker_id,
            domain_id=self._lease.domain_id,
            worker_dir=self.slot_dir / 'workers',
            recordings_dir=self.recordings_dir,
            terrain_dir=terrain_dir,
            campaign_seed=spec.campaign_seed,
            session=spec.session,
            marker_prefix=spec.campaign_id,
        )
        self.worker = Worker(
            setup,
            spec.worker_config,
            build_graph=spec.graph_builder,
            environment=env,
            terrains=self.picks,
            events=self.events,
            on_graph_gone=self._graph_gone,
            explore_radius_m=spec.explore_radius_m,
        )
        self._started = False
        self._offered: dict[str, RunOffer] = {}
        self._shm_due: float | None = None
        self.events.emit(
            'actor_ready',
            worker=spec.worker_id,
            node=self.node,
            node_ip=self.node_ip,
            pid=os.getpid(),
            domain_id=self._lease.domain_id,
            terrain_dir=str(terrain_dir),
            reconstructed=ray.get_runtime_context().was_current_actor_reconstructed,
        )

    # ----- driver API -------------------------------------------------------------------
    def poll(self, request: PollRequest) -> SlotReport:
        """Apply the driver's word, tick the worker once, offer finished runs."""
        now = time.monotonic()
        self.picks.queue.extend(request.picks)
        for stem in request.acked:
            self._offered.pop(stem, None)
            discard_run(self.recordings_dir, stem)
        for stem in request.rejected:
            self._offered.pop(stem, None)
            self._set_aside(stem)
        with _graph_signals():
            if request.stop:
                self.worker.request_stop(force=request.force)
            elif not self._started:
                self._started = True
                self.worker.instance = request.instances_before
                self.worker.start(now)
            self.worker.tick(now)
        if self._shm_due is not None and now >= self._shm_due:
            self._shm_due = None
            self._clean_shm('after teardown')
        self._offer_runs()
        return self._report(now)

    def shutdown(self) -> list[dict[str, Any]]:
        """Stop the graph (killing it if it lingers), clean shm, free the domain; last events."""
        self.worker.request_stop(force=True)
        deadline = time.monotonic() + SHUTDOWN_TIMEOUT_S
        while not self.worker.done and time.monotonic() < deadline:
            self.worker.tick(time.monotonic())
            time.sleep(SHUTDOWN_TICK_S)
        time.sleep(self.spec.shm_min_age_s)
        self._clean_shm('actor shutdown')
        self._lease.release()
        return self.events.drain()

    # ----- internals --------------------------------------------------------------------
    def _report(self, now: float) -> SlotReport:
        """Everything the driver shows and logs."""
        worker = self.worker
        return SlotReport(
            incarnation=self.incarnation,
            node=self.node,
            node_ip=self.node_ip,
            pid=os.getpid(),
            domain_id=self._lease.domain_id,
            state=worker.state.value,
            instance=worker.instance,
            terrain_id=worker.launch.terrain.terrain_id if worker.launch else None,
            uptime_s=worker.uptime_s(now),
            last_reason=worker.last_reason,
            live_stats=_stats_json(worker.live_stats()),
            finished_stats=_stats_json(worker.stats),
            picks_queued=len(self.picks.queue),
            events=self.events.drain(),
            offers=list(self._offered.values()),
            graph_pids=worker.graph_pids(),
        )

    def _offer_runs(self) -> None:
        """Put finished runs into the object store, a few at a time."""
        for stem in finished_runs(self.recordings_dir):
            if len(self._offered) >= MAX_OFFERED_RUNS:
                return
            if stem not in self._offered:
                self._offered[stem] = offer_run(
                    self.recordings_dir, stem, self._ray.put, self.spec.chunk_bytes
                )

    def _set_aside(self, stem: str) -> None:
        """A run the driver refused stays on the node for inspection, out of the offers."""
        aside = self.slot_dir / 'rejected'
        aside.mkdir(exist_ok=True)
        for path in self.recordings_dir.glob(f'{stem}.*'):
            os.replace(path, aside / path.name)

    def _graph_gone(self, now: float) -> None:
        """Clean the graph's shared memory once its files are old enough."""
        self._shm_due = now + self.spec.shm_min_age_s

    def _clean_shm(self, why: str) -> None:
        """Fast DDS files of dead processes on this node."""
        report = clean_dead_shm_files(self.spec.shm_dir, min_age_s=self.spec.shm_min_age_s)
        if report.removed_files or report.errors:
            self.events.emit(
                'shm_cleanup',
                worker=self.spec.worker_id,
                why=why,
                removed=len(report.removed_files),
                errors=report.errors,
            )

    def _kill_orphans(self) -> None:
        """Graph processes an earlier incarnation of this slot left on this node."""
        prefix = f'{self.spec.campaign_id}:{self.spec.worker_id}:'
        orphans = find_marked_processes(MARKER_ENV, prefix)
        if not orphans:
            return
        alive = end_processes(orphans, ORPHAN_TERM_TIMEOUT_S)
        self.events.emit(
            'orphans_killed',
            worker=self.spec.worker_id,
            pids=[p.pid for p in orphans],
            killed=[p.pid for p in alive],
            reason='graph processes of an earlier incarnation of this slot',
        )

    def _terrains(self) -> tuple[Path, dict[str, TerrainFile]]:
        """The terrain folder on this node: landed from the driver (sha256) or shared."""
        spec = self.spec
        if spec.terrains is None:
            assert spec.shared_terrain_dir is not None
            found = find_terrains(spec.shared_terrain_dir)
            return spec.shared_terrain_dir, {t.terrain_id: t for t in found}
        folder = spec.stage_root / 'terrains' / spec.terrain_set_sha256[:16]
        terrains = {}
        for shipment in spec.terrains:
            png = land_file(shipment.png, folder, self._ray.get)
            sidecar = land_file(shipment.sidecar, folder, self._ray.get)
            terrains[shipment.terrain_id] = TerrainFile(shipment.terrain_id, png, sidecar)
        return folder, terrains


def restore_child_signals() -> None:
    """Default SIGCHLD, so Popen sees real exit codes.

    Ray's core sets SIGCHLD to SIG_IGN with sigaction in its workers and in a driver after
    ray.init (signal.getsignal does not show it): waitpid then fails with ECHILD and Python
    reports every child's exit code as 0.
    """
    with contextlib.suppress(ValueError):  # only the main thread may set handlers
        signal.signal(signal.SIGCHLD, signal.SIG_DFL)


@contextlib.contextmanager
def _graph_signals() -> Iterator[None]:
    """SIGINT unblocked in this thread while graphs are spawned, so they inherit it so."""
    before = signal.pthread_sigmask(signal.SIG_UNBLOCK, _UNBLOCKED_FOR_GRAPHS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


def _stats_json(stats: Any) -> dict[str, Any]:
    """WorkerStats as plain values."""
    data = asdict(stats)
    data['restarts'] = dict(stats.restarts)
    return data
