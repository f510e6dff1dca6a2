"""`collect --backend ray`: each worker slot is a Ray actor; the driver writes the campaign.

The driver (this process) keeps the campaign folder to itself: it logs the events the actors
send, fetches every finished run through the object store, checks it as verify.py does and
gives it its final name. A slot's actor runs the usual Worker on its node (ray_actor.py).
A dead actor is restarted by Ray (max_restarts), on another node if its node is gone; runs it
had not delivered are not counted.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import hashlib
import os
from collections import Counter, defaultdict
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from process_supervisor.campaign import Campaign
from process_supervisor.collect import Supervisor
from process_supervisor.config import SupervisorConfig
from process_supervisor.errors import InputError
from process_supervisor.graph import GraphBuilder, RosGraph
from process_supervisor.ray_actor import (
    DEFAULT_STAGE_ROOT,
    PollRequest,
    SlotActor,
    SlotReport,
    SlotSpec,
    TerrainShipment,
    restore_child_signals,
)
from process_supervisor.run_transfer import (
    DEFAULT_CHUNK_BYTES,
    RunOffer,
    TransferError,
    receive_run,
    ship_file,
)
from process_supervisor.states import TERMINAL_STATES, WorkerState
from process_supervisor.terrain_choice import TerrainFile
from process_supervisor.worker import WorkerStats

DEFAULT_CPUS_PER_WORKER = 1.0
DEFAULT_MAX_ACTOR_RESTARTS = 20
# A local Ray started by the driver (no --ray-address) gets this much object store.
DEFAULT_OBJECT_STORE_BYTES = 200 * 1024 * 1024
# Picks queued at a slot ahead of its graph starts.
PICKS_AHEAD = 2
# After a failed call, the next one to a restarting or pending actor goes out this much later.
RETRY_AFTER_S = 1.0
# A chunk not fetched within this is lost with its actor (its node is probably gone).
FETCH_TIMEOUT_S = 60.0
# Ray starts workers at nice 15 and graphs inherit it: on a busy machine they then get a
# fraction of the CPU a local graph gets (bench/ray_vs_local: 0.68 of local footholds/h).
# Ray honours this variable in an actor's runtime_env (its job supervisor uses it the same way).
NICENESS_ENV = 'RAY_worker_niceness'
GRAPH_NICENESS = 0
# Graph trees die with their Ray worker even if a node process escaped PR_SET_PDEATHSIG.
SUBREAPER_ENV = 'RAY_kill_child_processes_on_worker_exit_with_raylet_subreaper'
_FIRST_LINE_CHARS = 200
S = WorkerState
BACKENDS = ('local', 'ray')
# Runs being fetched are checked here, outside recordings/, before their final rename.
INCOMING_DIR = '.incoming'


@dataclass(frozen=True)
class RayBackendConfig:
    """Knobs of the Ray backend (see docs/process_supervisor.md)."""

    # None: start Ray on this machine; 'auto' or HOST:PORT: join a running cluster.
    address: str | None = None
    cpus_per_worker: float = DEFAULT_CPUS_PER_WORKER
    max_actor_restarts: int = DEFAULT_MAX_ACTOR_RESTARTS
    # True: terrains are read from the same path on every node instead of being shipped.
    shared_terrains: bool = False
    chunk_bytes: int = DEFAULT_CHUNK_BYTES
    stage_root: Path = DEFAULT_STAGE_ROOT
    object_store_bytes: int = DEFAULT_OBJECT_STORE_BYTES

    def __post_init__(self) -> None:
        """Refuse values Ray cannot work with."""
        if self.cpus_per_worker <= 0:
            raise InputError(f'--ray-cpus-per-worker must be > 0, got {self.cpus_per_worker}')
        if self.max_actor_restarts < -1:
            raise InputError('--ray-max-restarts must be >= 0, or -1 for no limit')
        if self.chunk_bytes <= 0:
            raise InputError('chunk_bytes must be > 0')


@contextlib.contextmanager
def ray_session(config: RayBackendConfig) -> Iterator[None]:
    """Connect to (or start) Ray for one campaign; disconnect at the end."""
    import ray

    os.environ.setdefault(SUBREAPER_ENV, 'true')
    kwargs: dict[str, Any] = {'include_dashboard': False, 'log_to_driver': False}
    if config.address is None:
        kwargs['object_store_memory'] = config.object_store_bytes
    try:
        ray.init(address=config.address, **kwargs)
    except (ConnectionError, RuntimeError, ValueError) as err:
        raise InputError(
            f'cannot connect to Ray at {config.address}: {err}; start it with'
            ' `ray start --head` (README "More than one machine") or leave out'
            ' --ray-address to start one here'
        ) from err
    restore_child_signals()
    try:
        yield
    finally:
        ray.shutdown()


@dataclass(frozen=True)
class _SlotSetup:
    """What the progress view reads of a worker's setup."""

    domain_id: int


@dataclass(frozen=True)
class _SlotLaunch:
    """What the progress view reads of a worker's current launch."""

    terrain: TerrainFile


@dataclass
class _Banked:
    """Stats of a slot's earlier incarnations (their finished graphs)."""

    stats: WorkerStats = field(default_factory=lambda: WorkerStats(restarts=Counter()))

    def add(self, data: dict[str, Any]) -> None:
        """Add one incarnation's finished stats."""
        for name, value in data.items():
            if name == 'restarts':
                self.stats.restarts.update(value)
            else:
                setattr(self.stats, name, getattr(self.stats, name) + value)


class RemoteSlot:
    """The driver's side of one slot: polls its actor, logs its events, lands its runs."""

    def __init__(self, owner: RaySupervisor, index: int, spec: SlotSpec) -> None:
        """Nothing runs before start()."""
        self.owner = owner
        self.index = index
        self.spec = spec
        self.worker_id = spec.worker_id
        self.setup = _SlotSetup(spec.domain_id_base + index)
        self.state = S.STOPPED
        self.instance = 0
        self.launch: _SlotLaunch | None = None
        self.last_reason: str | None = None
        self.node: str | None = None
        self.actor: Any = None
        self.report: SlotReport | None = None
        self.graph_pids: dict[str, int] = {}
        self.runs_received = 0
        self.footholds_received = 0
        self.actor_losses = 0
        # A Ray slot's node has its own disk: its graph reports a full disk as a failed run
        # (the campaign's disk-full stop is for the local backend's shared folder).
        self.disk_full: str | None = None
        self._banked = _Banked()
        self._pending: Any = None
        self._shutdown_ref: Any = None
        self._closed = False
        self._retry_at = 0.0
        self._lost = False
        self._acked: list[str] = []
        self._rejected: list[str] = []
        self._stop = self._force = False
        self._uptime_s = 0.0

    # ----- the Worker-like interface the Supervisor and the progress view use ----------
    @property
    def done(self) -> bool:
        """True once the actor is shut down (after a stop) or the slot gave up."""
        return self._closed or (self.state is S.FAILED and not self._stop)

    def start(self, now: float) -> None:
        """Create the actor; Ray places it on a node with a free CPU."""
        import ray

        config = self.owner.ray_config
        actor_class = ray.remote(SlotActor)
        self.actor = actor_class.options(
            num_cpus=config.cpus_per_worker,
            max_restarts=config.max_actor_restarts,
            max_task_retries=0,
            scheduling_strategy='SPREAD',
            runtime_env={'env_vars': {NICENESS_ENV: str(GRAPH_NICENESS)}},
        ).remote(self.spec, self.owner.config.terrain_order)
        self.state = S.STARTING
        self.last_reason = 'waiting for a Ray node with a free CPU'

    def request_stop(self, *, force: bool = False) -> None:
        """Sent with the next poll."""
        self._stop = True
        self._force = self._force or force

    def uptime_s(self, now: float) -> float:
        """Uptime of the graph as of the last report."""
        return self._uptime_s

    def live_stats(self) -> WorkerStats:
        """Earlier incarnations plus the last report of this one."""
        total = _Banked()
        total.add(asdict(self._banked.stats))
        if self.report is not None:
            total.add(self.report.live_stats)
        return total.stats

    def tick(self, now: float) -> None:
        """Handle the last poll's reply if it came, send the next one."""
        import ray

        if self._closed or self.actor is None:
            return
        if self._shutdown_ref is not None:
            self._tick_shutdown()
            return
        if self._pending is not None:
            ready, _ = ray.wait([self._pending], timeout=0)
            if not ready:
                if self._stop and self._lost:
                    self._close('stopped while its actor was unreachable')
                return
            ref, self._pending = self._pending, None
            try:
                self._handle(ray.get(ref))
            except ray.exceptions.RayActorError as err:
                self._on_actor_error(now, err)
                return
        if (
            self._stop
            and self.state in TERMINAL_STATES
            and self.report is not None
            and not self.report.offers
            and not self._acked
            and not self._rejected
        ):
            self._shutdown_ref = self.actor.shutdown.remote()
            return
        if self._stop and self._lost:
            self._close('stopped while its actor was unreachable')
            return
        if now >= self._retry_at:
            self._pending = self.actor.poll.remote(self._request())

    # ----- internals --------------------------------------------------------------------
    def _request(self) -> PollRequest:
        """Top up the terrain picks; carry the acknowledgements and the stop."""
        queued = self.report.picks_queued if self.report is not None else 0
        picks = []
        for _ in range(PICKS_AHEAD - queued):
            pick = self.owner.chooser.choose()
            picks.append((pick.terrain.terrain_id, pick.pick_index))
        acked, rejected = tuple(self._acked), tuple(self._rejected)
        self._acked, self._rejected = [], []
        return PollRequest(
            picks=tuple(picks),
            acked=acked,
            rejected=rejected,
            stop=self._stop,
            force=self._force,
            instances_before=self.instance,
        )

    def _handle(self, report: SlotReport) -> None:
        """A reply: new incarnation?, events, runs, state for display."""
        events = self.owner.events
        if self.report is None or report.incarnation != self.report.incarnation:
            if self.report is not None:
                self._banked.add(self.report.finished_stats)
                if not self._lost:
                    self._note_silent_restart()
            if self._lost:
                events.emit(
                    'actor_restarted',
                    worker=self.worker_id,
                    node=report.node,
                    previous_node=self.node,
                    pid=report.pid,
                    domain_id=report.domain_id,
                )
            self._lost = False
        self.report = report
        self.node = report.node
        self.setup = _SlotSetup(report.domain_id)
        self._forward(report.events, report.node)
        for offer in report.offers:
            self._receive(offer, report.node)
        self.state = WorkerState(report.state)
        self.instance = report.instance
        terrain = self.owner.terrains_by_id.get(report.terrain_id or '')
        self.launch = _SlotLaunch(terrain) if terrain is not None else None
        self.last_reason = report.last_reason
        self.graph_pids = report.graph_pids
        self._uptime_s = report.uptime_s

    def _note_silent_restart(self) -> None:
        """A new incarnation answered though no call failed: it restarted between two polls."""
        self._lost = True
        self.actor_losses += 1
        self._log_lost(
            'restarted between polls', 'a new incarnation of the actor answered the poll', True
        )

    def _log_lost(self, cause: str, reason: str, restarting: bool) -> None:
        """The one `actor_lost` event, however the loss was noticed."""
        self.owner.events.emit(
            'actor_lost',
            worker=self.worker_id,
            node=self.node,
            cause=cause,
            reason=reason,
            instance=self.instance,
            restarting=restarting,
        )

    def _forward(self, records: list[dict[str, Any]], node: str | None) -> None:
        """The actor's events into the campaign log, with this slot's worker id and node."""
        for record in records:
            fields = {
                key: value for key, value in record.items() if key not in ('event', 'worker')
            }
            fields.setdefault('node', node)
            self.owner.events.emit(record['event'], worker=self.worker_id, **fields)

    def _receive(self, offer: RunOffer, node: str) -> None:
        """Land one finished run under recordings/<worker>/; acknowledge it either way."""
        import ray

        target = self.owner.campaign.recordings_dir(self.worker_id)
        incoming = self.owner.campaign.folder / INCOMING_DIR / self.worker_id
        # A resend (its acknowledgement was lost with an actor): checked, not counted twice.
        resend = all((target / shipped.name).exists() for shipped in offer.files)
        fetch = functools.partial(ray.get, timeout=FETCH_TIMEOUT_S)
        try:
            footholds = receive_run(offer, target, incoming, fetch, self.owner.recording_reader)
        except TransferError as err:
            self.owner.events.emit(
                'run_rejected', worker=self.worker_id, node=node, run=offer.stem, reason=str(err)
            )
            self._rejected.append(offer.stem)
            return
        except ray.exceptions.RayError as err:
            # The chunks died with their actor or node: the run is not counted.
            self.owner.events.emit(
                'run_lost',
                worker=self.worker_id,
                node=node,
                run=offer.stem,
                reason=_first_line(err),
            )
            return
        self._acked.append(offer.stem)
        if resend:
            return
        self.runs_received += 1
        self.footholds_received += footholds
        self.owner.events.emit(
            'run_received',
            worker=self.worker_id,
            node=node,
            run=offer.stem,
            footholds=footholds,
            bytes=sum(f.size_bytes for f in offer.files),
        )

    def _on_actor_error(self, now: float, err: Exception) -> None:
        """The actor died or is unreachable: Ray restarts it (maybe elsewhere); log it once."""
        self._retry_at = now + RETRY_AFTER_S
        # Ray does not restart an actor whose __init__ raised (also in a restart): every later
        # call fails the same way, so the slot fails now, with the reason.
        init_failed = bool(getattr(err, 'actor_init_failed', False))
        if self._lost and not init_failed:
            return
        if not self._lost:
            self._lost = True
            self.actor_losses += 1
            self.state = S.BACKOFF
            self.last_reason = f'actor lost on {self.node}: {_first_line(err)}'
        limit = self.owner.ray_config.max_actor_restarts
        gave_up = init_failed or (limit != -1 and self.actor_losses > limit)
        self._log_lost(type(err).__name__, _first_line(err), not gave_up)
        if not gave_up:
            return
        self.state = S.FAILED
        self.last_reason = (
            f'its actor could not set up on {self.node}: {_init_error(err)}'
            if init_failed
            else f'actor lost {self.actor_losses} times (limit --ray-max-restarts {limit})'
        )
        self.owner.events.emit(
            'failed', worker=self.worker_id, node=self.node, reason=self.last_reason
        )
        self._close('gave up')

    def _tick_shutdown(self) -> None:
        """Wait for the actor's last words, then kill it for good."""
        import ray

        ready, _ = ray.wait([self._shutdown_ref], timeout=0)
        if not ready:
            return
        with contextlib.suppress(ray.exceptions.RayError):
            self._forward(ray.get(self._shutdown_ref), self.node)
        self._close('campaign stopped')

    def _close(self, why: str) -> None:
        """Kill the actor without restart."""
        import ray

        if self.actor is not None:
            with contextlib.suppress(Exception):
                ray.kill(self.actor, no_restart=True)
        self.owner.events.emit('actor_stopped', worker=self.worker_id, node=self.node, reason=why)
        if self.state not in TERMINAL_STATES:
            self.state = S.STOPPED
        self._closed = True


class RaySupervisor(Supervisor):
    """The Supervisor's loop and summary, with Ray actors as workers."""

    def __init__(
        self,
        campaign: Campaign,
        config: SupervisorConfig,
        terrains: Sequence[TerrainFile],
        *,
        terrain_dir: Path,
        graph_builder: GraphBuilder,
        dds_profile: Path,
        ray_config: RayBackendConfig,
    ) -> None:
        """Ship terrains and the DDS profile; create the slots (actors start at start())."""
        import ray

        self.ray_config = ray_config
        self.terrains_by_id = {t.terrain_id: t for t in terrains}
        shipments = (
            None
            if ray_config.shared_terrains
            else tuple(
                TerrainShipment(
                    t.terrain_id, ship_file(t.png, ray.put), ship_file(t.sidecar, ray.put)
                )
                for t in terrains
            )
        )
        install = graph_builder.install_dir if isinstance(graph_builder, RosGraph) else None
        self._slot_spec = functools.partial(
            SlotSpec,
            campaign_id=campaign.campaign_id,
            session=campaign.session,
            campaign_seed=config.seed,
            domain_id_base=config.domain_id_base,
            worker_config=config.worker,
            graph_builder=graph_builder,
            dds_profile=ship_file(dds_profile, ray.put),
            terrains=shipments,
            terrain_set_sha256=_terrain_set_sha256(terrains),
            shared_terrain_dir=Path(terrain_dir) if ray_config.shared_terrains else None,
            install_dir=install,
            shm_dir=config.shm_dir,
            shm_min_age_s=config.shm_min_age_s,
            stage_root=ray_config.stage_root,
            chunk_bytes=ray_config.chunk_bytes,
            explore_radius_m=config.explore_radius_m,
        )
        # The local Supervisor's set-up (chooser, events, counters); its workers are slots.
        super().__init__(
            campaign,
            config,
            terrains,
            terrain_dir=terrain_dir,
            graph_builder=graph_builder,
            dds_profile=dds_profile,
        )
        # Domains are leased by each actor on its node, not here on the driver.
        for lease in self._domain_leases:
            lease.release()
        self._domain_leases = []

    def _make_worker(
        self,
        index: int,
        builder: GraphBuilder,
        dds_profile: Path | None,
        base_env: Mapping[str, str] | None,
        death_signal: Any,
    ) -> RemoteSlot:
        """Slot index: an actor to be, with its spec."""
        spec = self._slot_spec(index=index, worker_id=self.campaign.worker_id(index))
        return RemoteSlot(self, index, spec)

    def footholds_per_node(self) -> dict[str, int]:
        """Footholds in runs landed so far, by the node that recorded them."""
        per_node: dict[str, int] = defaultdict(int)
        for record in self.events.of_kind('run_received'):
            per_node[record.get('node') or '?'] += int(record.get('footholds', 0))
        return dict(sorted(per_node.items()))


def add_ray_arguments(parser: argparse.ArgumentParser) -> None:
    """--backend and the Ray options of `collect`."""
    add = parser.add_argument
    add(
        '--backend',
        choices=BACKENDS,
        default=BACKENDS[0],
        help='local: graphs on this machine; ray: one Ray actor per worker on a Ray cluster',
    )
    add(
        '--ray-address',
        help='with --backend ray: auto (the cluster `ray start` made on this'
        ' machine) or HOST:PORT of its head; default: start a Ray instance here',
    )
    add(
        '--ray-cpus-per-worker',
        type=float,
        default=DEFAULT_CPUS_PER_WORKER,
        help=f'CPUs each worker actor holds (default {DEFAULT_CPUS_PER_WORKER:g})',
    )
    add(
        '--ray-max-restarts',
        type=int,
        default=DEFAULT_MAX_ACTOR_RESTARTS,
        help=f'restarts of a dead worker actor (default {DEFAULT_MAX_ACTOR_RESTARTS}; -1: no'
        ' limit)',
    )
    add(
        '--ray-stage-dir',
        type=Path,
        default=DEFAULT_STAGE_ROOT,
        help='where each node keeps finished runs until the driver has them, and the graph'
        f' logs (default {DEFAULT_STAGE_ROOT})',
    )
    add(
        '--ray-shared-terrains',
        action='store_true',
        help='the --terrains folder exists at the same path on every node (else terrains are'
        ' shipped to the nodes and checked by sha256)',
    )


def ray_config_from_args(args: argparse.Namespace) -> RayBackendConfig:
    """The Ray backend's config from the --ray-* flags; InputError for a bad one."""
    if args.ray_shared_terrains and args.terrains is None:
        raise InputError('--ray-shared-terrains needs --terrains DIR on a path every node has')
    return RayBackendConfig(
        address=args.ray_address,
        cpus_per_worker=args.ray_cpus_per_worker,
        max_actor_restarts=args.ray_max_restarts,
        shared_terrains=args.ray_shared_terrains,
        stage_root=args.ray_stage_dir.absolute(),
    )


def backend_supervisor(
    args: argparse.Namespace,
    stack: contextlib.ExitStack,
    campaign: Campaign,
    config: SupervisorConfig,
    terrains: Sequence[TerrainFile],
    *,
    terrain_dir: Path,
    graph_builder: GraphBuilder,
    dds_profile: Path,
    base_env: Mapping[str, str] | None,
) -> Supervisor:
    """The Supervisor of --backend; a Ray session stays open in stack until the end."""
    if getattr(args, 'backend', 'local') != 'ray':
        return Supervisor(
            campaign,
            config,
            terrains,
            terrain_dir=terrain_dir,
            graph_builder=graph_builder,
            dds_profile=dds_profile,
            base_env=base_env,
        )
    ray_config = ray_config_from_args(args)
    stack.enter_context(ray_session(ray_config))
    return RaySupervisor(
        campaign,
        config,
        terrains,
        terrain_dir=terrain_dir,
        graph_builder=graph_builder,
        dds_profile=dds_profile,
        ray_config=ray_config,
    )


def _terrain_set_sha256(terrains: Sequence[TerrainFile]) -> str:
    """One hash over every terrain's id and files: the folder name of the set on a node."""
    from process_supervisor.run_transfer import sha256_of

    digest = hashlib.sha256()
    for terrain in sorted(terrains, key=lambda t: t.terrain_id):
        digest.update(terrain.terrain_id.encode())
        digest.update(sha256_of(terrain.png).encode())
        digest.update(sha256_of(terrain.sidecar).encode())
    return digest.hexdigest()


def _first_line(err: BaseException) -> str:
    """The first line of an exception's message, shortened."""
    text = str(err).strip().splitlines()
    return (text[0] if text else type(err).__name__)[:_FIRST_LINE_CHARS]


def _init_error(err: BaseException) -> str:
    """The last line of the traceback Ray carries for an actor whose __init__ raised."""
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    return lines[-1] if lines else type(err).__name__
