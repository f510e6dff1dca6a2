"""Spawn several commands as ONE process group; signal, reap and tear down the whole group."""

from __future__ import annotations

import contextlib
import ctypes
import os
import shlex
import signal
import subprocess
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import psutil

from process_supervisor.config import StopEscalation
from process_supervisor.errors import SpawnError

# prctl(2) option: signal delivered to the child when its parent (this supervisor) dies, so a
# SIGKILLed supervisor leaves no graph running on its own. Linux only.
_PR_SET_PDEATHSIG = 1
DEFAULT_PARENT_DEATH_SIGNAL = signal.SIGTERM
# Polling period of the blocking helpers (the worker itself is driven by tick()).
_BLOCKING_POLL_S = 0.02
# Signals after which the group also gets SIGCONT, so stopped (T) processes can act on them
# (systemd does the same).
_CONTINUE_AFTER = frozenset({signal.SIGINT, signal.SIGTERM})


@dataclass(frozen=True)
class Command:
    """One process of a group: a name for logs and events, and its argv."""

    name: str
    argv: tuple[str, ...]


@dataclass(frozen=True)
class ExitInfo:
    """How one process of the group ended."""

    name: str
    pid: int
    returncode: int

    @property
    def signal_name(self) -> str | None:
        """Name of the signal that killed the process, None if it exited by itself."""
        if self.returncode >= 0:
            return None
        try:
            return signal.Signals(-self.returncode).name
        except ValueError:
            return f'signal {-self.returncode}'

    def describe(self) -> str:
        """'recorder (pid 12) exited with code 3' or '... was killed by SIGKILL'."""
        how = (
            f'was killed by {self.signal_name}'
            if self.signal_name
            else (f'exited with code {self.returncode}')
        )
        return f'{self.name} (pid {self.pid}) {how}'


def _child_preexec(death_signal: signal.Signals | None) -> Callable[[], None]:
    """A preexec_fn giving every node default SIGINT/SIGQUIT and PR_SET_PDEATHSIG.

    A supervisor started in the background by a script (`foothold collect ... &`, nohup in a
    script) inherits SIGINT and SIGQUIT ignored, and exec keeps ignored signals ignored: the
    nodes would then sit out the polite SIGINT of every stop. libc is loaded here, before
    the fork; the child only makes the calls.
    """
    libc = ctypes.CDLL(None, use_errno=True)
    libc.signal.restype = ctypes.c_void_p
    libc.signal.argtypes = (ctypes.c_int, ctypes.c_void_p)
    defaults = (int(signal.SIGINT), int(signal.SIGQUIT))
    death = int(death_signal) if death_signal is not None and Path('/proc/self').exists() else 0

    def preexec() -> None:
        for number in defaults:
            libc.signal(number, None)  # SIG_DFL
        if death:
            libc.prctl(_PR_SET_PDEATHSIG, death, 0, 0, 0)

    return preexec


def find_group_processes(pgid: int, marker: tuple[str, str] | None = None) -> list[psutil.Process]:
    """Live (non-zombie) processes in process group pgid, or carrying the env marker."""
    found = []
    own_pid = os.getpid()
    for proc in psutil.process_iter(['status']):
        if proc.pid == own_pid or proc.info['status'] == psutil.STATUS_ZOMBIE:
            continue
        try:
            if os.getpgid(proc.pid) == pgid:
                found.append(proc)
            elif marker is not None and proc.environ().get(marker[0]) == marker[1]:
                # Escaped the group (setsid, daemonised) but inherited the marker.
                found.append(proc)
        except (psutil.Error, ProcessLookupError, PermissionError):
            continue
    return found


def find_marked_processes(key: str, prefix: str) -> list[psutil.Process]:
    """Live processes whose environment variable key starts with prefix (orphan search)."""
    found = []
    for proc in psutil.process_iter(['status']):
        if proc.pid == os.getpid() or proc.info['status'] == psutil.STATUS_ZOMBIE:
            continue
        with contextlib.suppress(psutil.Error):
            if proc.environ().get(key, '').startswith(prefix):
                found.append(proc)
    return found


def end_processes(procs: Sequence[psutil.Process], timeout_s: float) -> list[psutil.Process]:
    """SIGTERM each, SIGKILL the ones still alive after timeout_s; returns those killed."""
    for proc in procs:
        with contextlib.suppress(psutil.Error):
            proc.terminate()
    _, alive = psutil.wait_procs(procs, timeout=timeout_s)
    for proc in alive:
        with contextlib.suppress(psutil.Error):
            proc.kill()
    return alive


class ProcessGroup:
    """Commands started as one process group; the first one leads it."""

    def __init__(
        self,
        commands: Sequence[Command],
        *,
        env: Mapping[str, str],
        log_dir: Path | None = None,
        cwd: Path | None = None,
        marker: tuple[str, str] | None = None,
        parent_death_signal: signal.Signals | None = DEFAULT_PARENT_DEATH_SIGNAL,
    ) -> None:
        """Store what to spawn; nothing runs before spawn()."""
        if not commands:
            raise SpawnError('a process group needs at least one command')
        self.commands = tuple(commands)
        self.env = dict(env)
        if marker is not None:
            self.env[marker[0]] = marker[1]
        self.log_dir = log_dir
        self.cwd = cwd
        self.marker = marker
        self.parent_death_signal = parent_death_signal
        self.pgid: int | None = None
        self.processes: dict[str, subprocess.Popen[bytes]] = {}
        self.exits: list[ExitInfo] = []
        self._reported: set[str] = set()

    def spawn(self) -> None:
        """Start every command; the first leads a new process group, the others join it.

        The group stays in the supervisor's session (a group cannot span sessions) but is not
        its foreground group, so a Ctrl-C on the terminal reaches the supervisor only, which
        then stops the graphs in order.
        """
        preexec = _child_preexec(self.parent_death_signal)
        for command in self.commands:
            log = self._open_log(command.name)
            if log is not None:
                header = f'# foothold process supervisor runs: {shlex.join(command.argv)}\n'
                log.write(header.encode())
                log.flush()
            # process_group=0: setpgid(0, 0) in the child, a new group led by itself.
            group = 0 if self.pgid is None else self.pgid
            try:
                proc = subprocess.Popen(
                    command.argv,
                    env=self.env,
                    cwd=self.cwd,
                    stdin=subprocess.DEVNULL,
                    stdout=log,
                    stderr=subprocess.STDOUT if log else None,
                    # The supervisor is single-threaded by design (no refresh thread either).
                    preexec_fn=preexec,
                    process_group=group,  # noqa: PLW1509
                )
            except (OSError, subprocess.SubprocessError) as err:
                message = (
                    f'cannot start {command.name} ({command.argv[0]}): {err}; check that the'
                    ' executable exists and is executable (build the workspace or pass --install)'
                )
                raise SpawnError(message) from err
            finally:
                if log is not None:
                    log.close()
            self.processes[command.name] = proc
            if self.pgid is None:
                self.pgid = proc.pid

    def _open_log(self, name: str) -> IO[bytes] | None:
        """Append-mode log file of one process (a pipe would block a chatty child)."""
        if self.log_dir is None:
            return None
        self.log_dir.mkdir(parents=True, exist_ok=True)
        return open(self.log_dir / f'{name}.log', 'ab')

    @property
    def pids(self) -> dict[str, int]:
        """Process id of every spawned command, by name."""
        return {name: proc.pid for name, proc in self.processes.items()}

    def running_pids(self) -> dict[str, int]:
        """Process ids of the commands not yet reaped."""
        return {n: p.pid for n, p in self.processes.items() if p.returncode is None}

    def poll(self) -> list[ExitInfo]:
        """Reap the commands that ended since the last poll and return how they ended."""
        new = []
        for name, proc in self.processes.items():
            if name in self._reported or proc.poll() is None:
                continue
            self._reported.add(name)
            info = ExitInfo(name=name, pid=proc.pid, returncode=proc.returncode)
            self.exits.append(info)
            new.append(info)
        return new

    def members(self) -> list[psutil.Process]:
        """Live processes of the group (grandchildren included) and escaped marked ones."""
        if self.pgid is None:
            return []
        return find_group_processes(self.pgid, self.marker)

    def describe_members(self) -> list[str]:
        """'name (pid N, status)' of each live member: who held out when a stop escalates."""
        names = {proc.pid: name for name, proc in self.processes.items()}
        described = []
        for proc in self.members():
            with contextlib.suppress(psutil.Error):
                name = names.get(proc.pid) or proc.name()
                described.append(f'{name} (pid {proc.pid}, {proc.status()})')
        return described

    def send(self, sig: signal.Signals) -> None:
        """Send sig to the whole group and to escaped marked processes; SIGCONT after."""
        if self.pgid is None:
            return
        for number in (sig, signal.SIGCONT) if sig in _CONTINUE_AFTER else (sig,):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(self.pgid, number)
        for proc in self.members():
            with contextlib.suppress(psutil.Error, ProcessLookupError):
                if os.getpgid(proc.pid) != self.pgid:
                    proc.send_signal(sig)

    def is_gone(self) -> bool:
        """True once every command is reaped and no process of the group is left."""
        self.poll()
        if any(proc.returncode is None for proc in self.processes.values()):
            return False
        if self.pgid is None:
            return True
        try:
            os.killpg(self.pgid, 0)
            occupied = True
        except ProcessLookupError:
            occupied = False  # nobody left in the group, not even a zombie
        except PermissionError:
            occupied = True  # a member changed its user id; still a member
        # Zombies of an init that does not reap do not count.
        if occupied and find_group_processes(self.pgid):
            return False
        # The group is empty: one scan of the environments for processes that left it.
        return not self.members()


@dataclass
class TeardownResult:
    """What a teardown took: signals sent, time, and processes that survived SIGKILL."""

    signals: list[str] = field(default_factory=list)
    # Per escalated signal (after the first), the processes still alive when it was sent.
    holdouts: dict[str, list[str]] = field(default_factory=dict)
    duration_s: float = 0.0
    survivors: list[int] = field(default_factory=list)
    exits: list[ExitInfo] = field(default_factory=list)

    @property
    def last_signal(self) -> str | None:
        """The strongest signal that was needed."""
        return self.signals[-1] if self.signals else None


class Teardown:
    """Non-blocking stop escalation SIGINT -> SIGTERM -> SIGKILL on a whole process group."""

    def __init__(self, group: ProcessGroup, escalation: StopEscalation, now: float) -> None:
        """Send the first signal at once; later ones come from step()."""
        self.group = group
        self._phases = escalation.phases()
        self._phase = -1
        self._started_at = now
        self._deadline = now
        self.done = False
        self.result = TeardownResult()
        self._enter_next_phase(now)

    def _enter_next_phase(self, now: float) -> None:
        """Send the next signal of the escalation and arm its timeout."""
        self._phase += 1
        sig, timeout_s = self._phases[self._phase]
        if self._phase > 0:
            self.result.holdouts[sig.name] = self.group.describe_members()
        self.group.send(sig)
        self.result.signals.append(sig.name)
        self._deadline = now + timeout_s

    def force(self, now: float) -> None:
        """Skip the polite signals: SIGKILL now (a second Ctrl-C)."""
        if not self.done and self._phase < len(self._phases) - 1:
            self._phase = len(self._phases) - 2
            self._enter_next_phase(now)

    def step(self, now: float) -> bool:
        """Advance the escalation; True once the group is gone (or SIGKILL timed out)."""
        if self.done:
            return True
        if self.group.is_gone():
            return self._finish(now, survivors=[])
        if now < self._deadline:
            return False
        if self._phase < len(self._phases) - 1:
            self._enter_next_phase(now)
            return False
        # Survived SIGKILL for sigkill_timeout_s: uninterruptible sleep (D) or another owner.
        return self._finish(now, survivors=[proc.pid for proc in self.group.members()])

    def _finish(self, now: float, survivors: list[int]) -> bool:
        """Record the outcome and mark the teardown done."""
        self.group.poll()
        self.result.duration_s = now - self._started_at
        self.result.survivors = survivors
        self.result.exits = list(self.group.exits)
        self.done = True
        return True


def stop_group(group: ProcessGroup, escalation: StopEscalation) -> TeardownResult:
    """Tear the group down, blocking until it is gone (for tools and tests)."""
    teardown = Teardown(group, escalation, time.monotonic())
    while not teardown.step(time.monotonic()):
        time.sleep(_BLOCKING_POLL_S)
    return teardown.result
