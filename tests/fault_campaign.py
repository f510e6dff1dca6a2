"""Helpers of the fault-injection tests with real graphs: a broken graph builder, a watcher
that times every worker transition, Fast DDS file tracking and a check of recordings on disk."""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import psutil

from foothold_msgs_py.run_files import BAG_SUFFIX, RECORDING_SUFFIX, run_stem, run_suffix
from foothold_recorder.bag import read_bag
from foothold_recorder.recording import read_recording
from process_supervisor.collect import Supervisor
from process_supervisor.graph import GraphBuilder, GraphLaunch
from process_supervisor.process_group import Command
from process_supervisor.shm_cleanup import LOCK_SUFFIXES, files_in_use, group_name
from process_supervisor.states import WorkerState
from process_supervisor.worker import Worker

SHM_DIR = Path('/dev/shm')
TERRAIN_PARAMETER = 'terrain_file:='
# Nodes that load the terrain at start and exit at once (code 1) if it is missing.
TERRAIN_NODES = frozenset({'simulator', 'robot_supervisor'})
FINAL_SUFFIXES = (RECORDING_SUFFIX, BAG_SUFFIX)  # what the recorder writes
PORT_GROUP_PREFIX = 'fastrtps_port'
MAPS_PATH_FIELD = 5  # /proc/<pid>/maps: address perms offset dev inode path
DEAD_STATUSES = frozenset({psutil.STATUS_ZOMBIE, psutil.STATUS_DEAD})
# (file name, device, inode): a file of /dev/shm, told apart from a later one of the same name.
ShmId = tuple[str, int, int]


class MissingTerrainFor:
    """GraphBuilder: the base graph, but some workers' terrain nodes get a missing terrain."""

    def __init__(self, base: GraphBuilder, workers: Iterable[int], missing: Path) -> None:
        """Workers by index; missing is a terrain path that does not exist."""
        self.base = base
        self.workers = frozenset(workers)
        self.missing = missing

    def __call__(self, launch: GraphLaunch) -> list[Command]:
        """The base commands, with terrain_file replaced for the listed workers."""
        commands = list(self.base(launch))
        if launch.worker_index not in self.workers:
            return commands
        return [
            self._broken(command) if command.name in TERRAIN_NODES else command
            for command in commands
        ]

    def _broken(self, command: Command) -> Command:
        """The command with its terrain_file parameter pointing at the missing file."""
        argv = tuple(
            f'{TERRAIN_PARAMETER}{self.missing}' if arg.startswith(TERRAIN_PARAMETER) else arg
            for arg in command.argv
        )
        assert argv != command.argv, f'{command.name} has no {TERRAIN_PARAMETER} parameter'
        return dataclasses.replace(command, argv=argv)


@dataclass(frozen=True)
class Transition:
    """A worker state change as the watcher saw it right after the tick that made it."""

    at: float
    worker: str
    instance: int
    before: WorkerState
    after: WorkerState


def alive(pid: int) -> bool:
    """True if the process exists and has not exited (a zombie has)."""
    try:
        return psutil.Process(pid).status() not in DEAD_STATUSES
    except psutil.NoSuchProcess:
        return False


def shm_groups_of(pid: int, shm_dir: Path = SHM_DIR) -> set[str]:
    """Base names of the Fast DDS file groups in shm_dir one process has open or mapped."""
    paths: set[str] = set()
    proc = Path('/proc') / str(pid)
    try:
        with open(proc / 'maps', encoding='utf-8', errors='replace') as maps:
            for line in maps:
                parts = line.split(maxsplit=MAPS_PATH_FIELD)
                if len(parts) > MAPS_PATH_FIELD:
                    paths.add(parts[MAPS_PATH_FIELD].rstrip('\n'))
        for fd in os.listdir(proc / 'fd'):
            try:
                paths.add(os.readlink(proc / 'fd' / fd))
            except OSError:
                continue
    except (FileNotFoundError, ProcessLookupError):
        pass
    groups = set()
    for path in paths:
        path = path.removesuffix(' (deleted)')
        if os.path.dirname(path) == str(shm_dir) and (base := group_name(os.path.basename(path))):
            groups.add(base)
    return groups


def shm_snapshot(shm_dir: Path = SHM_DIR, groups: set[str] | None = None) -> set[ShmId]:
    """Fast DDS files in shm_dir (only those of the given groups, if given)."""
    found = set()
    with os.scandir(shm_dir) as entries:
        for entry in entries:
            base = group_name(entry.name)
            if base is None or (groups is not None and base not in groups):
                continue
            try:
                info = entry.stat(follow_symlinks=False)
            except FileNotFoundError:
                continue
            found.add((entry.name, info.st_dev, info.st_ino))
    return found


@dataclass(frozen=True)
class ShmLeftovers:
    """Files of dead graph processes still in the shm folder, by whether the docs allow them."""

    unexplained: list[str]  # must not exist: the supervisor removes these
    # Lock-less port groups (port + mutex) are kept while some process cannot be inspected
    # (docs/process_supervisor.md, Limits); their names are reused per port.
    kept_lockless_ports: list[str]
    uninspectable_processes: int


def dead_leftovers(
    tracked: set[ShmId], before: set[ShmId], shm_dir: Path = SHM_DIR
) -> ShmLeftovers:
    """Tracked files still on disk, not there before, of groups no live process uses.

    A group (a port or segment, its lock and its mutex) is one owner's: a live process that
    maps the port but has closed its mutex still owns the mutex.
    """
    now = shm_snapshot(shm_dir)
    candidates = (tracked & now) - before
    if not candidates:
        return ShmLeftovers([], [], 0)
    groups = {group_name(name) for name, _, _ in candidates}
    group_files = {item for item in now if group_name(item[0]) in groups}
    in_use, uninspectable = files_in_use({name for name, _, _ in group_files})
    live = {group_name(name) for name, dev, ino in group_files if (dev, ino) in in_use}
    locked = {group_name(name) for name, _, _ in group_files if name.endswith(LOCK_SUFFIXES)}
    dead = sorted(name for name, _, _ in candidates if group_name(name) not in live)
    allowed = [
        name
        for name in dead
        if uninspectable
        and group_name(name) not in locked
        and (group_name(name) or '').startswith(PORT_GROUP_PREFIX)
    ]
    unexplained = [name for name in dead if name not in allowed]
    return ShmLeftovers(unexplained, allowed, uninspectable)


@dataclass
class Watcher:
    """Ticks a Supervisor and notes, after every tick, what the tests assert on.

    It times every worker transition, remembers when each graph process was last seen alive,
    when each graph's sim time last advanced and which Fast DDS files (by inode) every graph's
    processes used.
    """

    supervisor: Supervisor
    tick_s: float
    shm_dir: Path = SHM_DIR
    shm_sample_every: int = 5
    transitions: list[Transition] = field(default_factory=list)
    last_alive: dict[int, float] = field(default_factory=dict)
    shm_files: dict[tuple[str, int], set[ShmId]] = field(default_factory=dict)
    # (worker, graph instance) -> when its status last showed the sim time advance.
    sim_advanced_at: dict[tuple[str, int], float] = field(default_factory=dict)
    _best_sim_s: dict[tuple[str, int], float] = field(default_factory=dict)
    _states: dict[str, WorkerState] = field(default_factory=dict)
    _ticks: int = 0

    def tick(self) -> float:
        """One supervisor tick and one observation; returns its time."""
        now = time.monotonic()
        self.supervisor.tick(now)
        self.observe(self.supervisor, now)
        return now

    def observe(self, supervisor: Supervisor, now: float) -> None:
        """Note transitions, live pids and (every few ticks) the graphs' shm files."""
        self._ticks += 1
        for worker in supervisor.workers:
            before = self._states.get(worker.worker_id, WorkerState.STOPPED)
            if worker.state is not before:
                self.transitions.append(
                    Transition(now, worker.worker_id, worker.instance, before, worker.state)
                )
                self._states[worker.worker_id] = worker.state
            for pid in worker.graph_pids().values():
                if alive(pid):
                    self.last_alive[pid] = now
            status = worker.monitor.status if worker.monitor is not None else None
            key = (worker.worker_id, worker.instance)
            if status is not None and status.sim_time_s > self._best_sim_s.get(key, -1.0):
                self._best_sim_s[key] = status.sim_time_s
                self.sim_advanced_at[key] = now
        if self._ticks % self.shm_sample_every == 0:
            self.sample_shm()

    def sample_shm(self) -> None:
        """Add the Fast DDS files the live graph processes use now to their graph's set."""
        for worker in self.supervisor.workers:
            groups: set[str] = set()
            for pid in worker.graph_pids().values():
                groups |= shm_groups_of(pid, self.shm_dir)
            if groups:
                key = (worker.worker_id, worker.instance)
                files = shm_snapshot(self.shm_dir, groups)
                self.shm_files.setdefault(key, set()).update(files)

    def all_shm_files(self) -> set[ShmId]:
        """Every Fast DDS file any graph of the campaign was seen using."""
        return set().union(*self.shm_files.values()) if self.shm_files else set()

    def drive(self, until: Callable[[], bool], timeout_s: float, what: str) -> float:
        """Tick until until() holds; AssertionError naming what after timeout_s. Time taken."""
        start = time.monotonic()
        while not until():
            if time.monotonic() - start > timeout_s:
                states = {w.worker_id: w.state.value for w in self.supervisor.workers}
                raise AssertionError(f'{what}: not within {timeout_s:g} s (states {states})')
            self.tick()
            time.sleep(self.tick_s)
        return time.monotonic() - start

    def of(self, worker: Worker, since: float = float('-inf')) -> list[Transition]:
        """Transitions of one worker at or after since."""
        return [t for t in self.transitions if t.worker == worker.worker_id and t.at >= since]


def run_in_progress(worker: Worker) -> bool:
    """True if the worker's graph is RUNNING and its robot supervisor reports a run."""
    status = worker.monitor.status if worker.monitor is not None else None
    return worker.state is WorkerState.RUNNING and bool(status and status.current_run_id)


@dataclass
class RecordingsOnDisk:
    """Every file under a recordings folder, sorted by what it is."""

    whole_runs: set[str] = field(default_factory=set)  # stems with a whole .json and .mcap
    final_files: list[str] = field(default_factory=list)
    bad_final: list[str] = field(default_factory=list)  # final name, but does not read whole
    unpaired: list[str] = field(default_factory=list)  # a whole .json or .mcap alone
    hidden: list[str] = field(default_factory=list)  # temporary names of unfinished files
    stray: list[str] = field(default_factory=list)  # neither a final nor a hidden name


def check_recordings(root: Path) -> RecordingsOnDisk:
    """Read every final-named file under root with the recorder's own readers."""
    found = RecordingsOnDisk()
    whole: dict[str, set[str]] = {}
    for path in sorted(p for p in root.rglob('*') if p.is_file()):
        if path.name.startswith('.'):
            found.hidden.append(str(path))
            continue
        suffix = run_suffix(path.name)
        if suffix not in FINAL_SUFFIXES:
            found.stray.append(str(path))
            continue
        found.final_files.append(str(path))
        try:
            if suffix == RECORDING_SUFFIX:
                read_recording(path)
            else:
                for _ in read_bag(path):
                    pass
        except Exception as err:  # noqa: BLE001 - any reader failure is a bad final file
            found.bad_final.append(f'{path}: {type(err).__name__}: {err}')
            continue
        whole.setdefault(str(path.with_name(run_stem(path.name))), set()).add(suffix)
    for stem, suffixes in whole.items():
        if set(FINAL_SUFFIXES) <= suffixes:
            found.whole_runs.add(Path(stem).name)
        else:
            found.unpaired.append(stem)
    return found
