"""The campaign folder: lock, sessions, events.jsonl, summary.json; never overwrites data.

Layout (docs/process_supervisor.md):
    campaign.json            id and creation time; the disk use, updated at each session end
    campaign.lock            flock'ed by the supervisor working in the folder
    events.jsonl             one JSON object per line, appended by every session
    summary.json             summary of all sessions, recomputed from events at each end
    sessions/s001.json       resolved config and command line of each session
    recordings/s001-w0/      the recorder's output of worker 0 in session s001
    workers/s001-w0/graph-0001/   status.json and node logs of each graph start
"""

from __future__ import annotations

import contextlib
import datetime as dt
import errno
import fcntl
import json
import os
import socket
import sys
import tempfile
import time
import uuid
from collections import deque
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, Self

from foothold_msgs_py.atomic_file import write_json
from foothold_msgs_py.file_mode import OPEN_MODE
from process_supervisor.errors import CampaignLockedError, InputError

CAMPAIGN_FILE = 'campaign.json'
LOCK_FILE = 'campaign.lock'
EVENTS_FILE = 'events.jsonl'
SUMMARY_FILE = 'summary.json'
SESSIONS_DIR = 'sessions'
RECORDINGS_DIR = 'recordings'
WORKERS_DIR = 'workers'
TERRAINS_DIR = 'terrains'
# Events kept in memory for the programmatic API (the file keeps them all).
EVENTS_IN_MEMORY = 100_000
_MAX_SESSIONS = 999


def write_json_atomic(path: Path, data: Any) -> None:
    """Replace `path` with `data` as JSON, atomically: the file is always whole."""
    write_json(path, data, replace=True, indent=2, sort_keys=True)


def _create_json(path: Path, data: Any) -> bool:
    """Create path with JSON content only if it does not exist yet; False if it existed."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, OPEN_MODE)
    except FileExistsError:
        return False
    with os.fdopen(fd, 'w', encoding='utf-8') as out:
        json.dump(data, out, indent=2, sort_keys=True)
        out.write('\n')
    return True


def iso_time(unix_s: float) -> str:
    """UTC ISO 8601 time with milliseconds."""
    stamp = dt.datetime.fromtimestamp(unix_s, tz=dt.UTC)
    return stamp.isoformat(timespec='milliseconds')


def read_events(path: Path) -> Iterator[dict[str, Any]]:
    """The events of an events.jsonl file; a line cut by a crash is skipped."""
    try:
        lines = path.read_text(encoding='utf-8').splitlines()
    except FileNotFoundError:
        return
    for line in lines:
        with contextlib.suppress(json.JSONDecodeError):
            record = json.loads(line)
            if isinstance(record, dict):
                yield record


class EventLog:
    """Appends events as JSON lines (flushed and fsynced) and keeps recent ones in memory."""

    def __init__(
        self,
        path: Path | None,
        *,
        session: str,
        clock: Callable[[], float] = time.time,
        echo: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        """path None keeps events in memory only (unit tests)."""
        self.path = path
        self.session = session
        self.clock = clock
        self.echo = echo
        self.records: deque[dict[str, Any]] = deque(maxlen=EVENTS_IN_MEMORY)
        self.write_errors = 0
        self._file = None
        if path is not None:
            # Held open for the whole session; closed by close().
            self._file = open(path, 'a', encoding='utf-8')  # noqa: SIM115
            if self._file.tell() > 0 and not _ends_with_newline(path):
                self._file.write('\n')  # the previous session died mid-line

    def emit(self, event: str, *, worker: str | None = None, **fields: Any) -> dict[str, Any]:
        """Record one event with its time, session and worker."""
        now = self.clock()
        record = {
            'time': round(now, 3),
            'time_iso': iso_time(now),
            'session': self.session,
            'event': event,
        }
        if worker is not None:
            record['worker'] = worker
        record.update(fields)
        self.records.append(record)
        if self._file is not None:
            try:
                self._file.write(json.dumps(record, default=str) + '\n')
                self._file.flush()
                os.fsync(self._file.fileno())
            except OSError as err:
                # A full disk must not take the supervisor (and so every graph) down with it.
                self.write_errors += 1
                if self.write_errors == 1:
                    print(
                        f'warning: cannot write {self.path} ({err.strerror}); events are kept'
                        ' in memory only until it works again',
                        file=sys.stderr,
                    )
        if self.echo is not None:
            self.echo(record)
        return record

    def of_kind(self, *events: str) -> list[dict[str, Any]]:
        """The in-memory events of the given kinds, oldest first."""
        return [record for record in self.records if record['event'] in events]

    def close(self) -> None:
        """Close the file (idempotent)."""
        if self._file is not None:
            with contextlib.suppress(OSError):  # a full disk was reported at emit()
                self._file.close()
            self._file = None


def _ends_with_newline(path: Path) -> bool:
    """True if the file's last byte is a newline."""
    with open(path, 'rb') as file:
        file.seek(-1, os.SEEK_END)
        return file.read(1) == b'\n'


class Campaign:
    """An opened (locked) campaign folder for one session of the supervisor."""

    def __init__(
        self, folder: Path, lock_fd: int, campaign_id: str, session: int, events: EventLog
    ) -> None:
        """Use Campaign.open()."""
        self.folder = folder
        self._lock_fd: int | None = lock_fd
        self.campaign_id = campaign_id
        self.session = session
        self.events = events

    @property
    def session_id(self) -> str:
        """'s001' for the first session of the campaign."""
        return f's{self.session:03d}'

    @classmethod
    def open(
        cls,
        folder: Path,
        *,
        argv: list[str] | None = None,
        echo: Callable[[dict[str, Any]], None] | None = None,
    ) -> Campaign:
        """Create or resume a campaign folder, refusing if another supervisor holds it."""
        folder = Path(folder).absolute()
        _make_writable_folder(folder)
        lock_fd = _lock(folder / LOCK_FILE)
        try:
            campaign_id = _campaign_id(folder)
            session = _new_session(folder, argv if argv is not None else sys.argv)
            events = EventLog(folder / EVENTS_FILE, session=f's{session:03d}', echo=echo)
        except BaseException:
            os.close(lock_fd)
            raise
        for name in (RECORDINGS_DIR, WORKERS_DIR):
            (folder / name).mkdir(exist_ok=True)
        return cls(folder, lock_fd, campaign_id, session, events)

    def worker_id(self, index: int) -> str:
        """'s001-w0': worker ids are new in every session, so resuming overwrites nothing."""
        return f'{self.session_id}-w{index}'

    def recordings_dir(self, worker_id: str) -> Path:
        """Where the recorder of that worker writes."""
        return self.folder / RECORDINGS_DIR / worker_id

    def worker_dir(self, worker_id: str) -> Path:
        """Status files and logs of that worker's graph starts."""
        return self.folder / WORKERS_DIR / worker_id

    @property
    def terrains_dir(self) -> Path:
        """Where a default terrain set is generated when no --terrains is given."""
        return self.folder / TERRAINS_DIR

    @property
    def session_file(self) -> Path:
        """sessions/sNNN.json of this session."""
        return self.folder / SESSIONS_DIR / f'{self.session_id}.json'

    def previous_events(self) -> list[dict[str, Any]]:
        """Events of the earlier sessions (to continue the terrain rotation)."""
        return [
            e
            for e in read_events(self.folder / EVENTS_FILE)
            if e.get('session') != self.session_id
        ]

    def update_session(self, **fields: Any) -> None:
        """Add fields to this session's own file."""
        data = json.loads(self.session_file.read_text(encoding='utf-8'))
        data.update(fields)
        write_json_atomic(self.session_file, data)

    def update_info(self, **fields: Any) -> None:
        """Add fields to campaign.json (its id and creation time stay as they are)."""
        path = self.folder / CAMPAIGN_FILE
        data = json.loads(path.read_text(encoding='utf-8'))
        data.update(fields)
        write_json_atomic(path, data)

    def write_summary(self, summary: dict[str, Any]) -> Path:
        """Replace summary.json (derived from events.jsonl, so nothing is lost)."""
        path = self.folder / SUMMARY_FILE
        write_json_atomic(path, summary)
        return path

    def discard_session(self) -> None:
        """Give this session back before it wrote anything (nothing to do, or refused); close.

        A campaign created by this very session is removed again, so a refused first start
        leaves no folder behind; an earlier campaign is left exactly as it was.
        """
        fresh = self.session == 1 and not self.events.records
        self.session_file.unlink(missing_ok=True)
        self.close()
        if not fresh or (self.folder / EVENTS_FILE).stat().st_size:
            return
        for name in (SESSIONS_DIR, RECORDINGS_DIR, WORKERS_DIR):
            with contextlib.suppress(OSError):  # left alone if anything is in it
                (self.folder / name).rmdir()
        for name in (EVENTS_FILE, CAMPAIGN_FILE, LOCK_FILE):
            (self.folder / name).unlink(missing_ok=True)
        with contextlib.suppress(OSError):
            self.folder.rmdir()

    def close(self) -> None:
        """Close the events file and release the lock (idempotent)."""
        self.events.close()
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self) -> Self:
        """Context manager: closes on exit."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Release the folder."""
        self.close()


def _make_writable_folder(folder: Path) -> None:
    """Create the folder and prove it is writable; refuse a non-empty non-campaign folder."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as err:
        reason = err.strerror or str(err)
        raise InputError(
            f'output folder {folder} is not writable ({reason}): pass --out with a'
            ' folder you can write to'
        ) from err
    if not (folder / CAMPAIGN_FILE).exists() and any(
        p.name != LOCK_FILE for p in folder.iterdir()
    ):
        raise InputError(
            f'{folder} is not empty and is not a campaign folder: pass --out with a'
            ' new or empty folder, or an earlier campaign to resume it'
        )


def _lock(path: Path) -> int:
    """flock the lock file; CampaignLockedError naming the holder if another one has it."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT, OPEN_MODE)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as err:
        holder = os.pread(fd, 4096, 0).decode(errors='replace').strip() or 'unknown'
        os.close(fd)
        if err.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):
            raise InputError(f'cannot lock {path}: {err.strerror}') from err
        raise CampaignLockedError(
            f'another supervisor is already working in {path.parent} ({holder}); stop it first'
            ' or pass another --out folder'
        ) from None
    info = json.dumps(
        {'pid': os.getpid(), 'host': socket.gethostname(), 'since': iso_time(time.time())}
    )
    os.ftruncate(fd, 0)
    os.pwrite(fd, info.encode() + b'\n', 0)
    return fd


def _campaign_id(folder: Path) -> str:
    """The campaign's id: created with campaign.json on first use, read on resume."""
    path = folder / CAMPAIGN_FILE
    _create_json(path, {'campaign_id': uuid.uuid4().hex, 'created': iso_time(time.time())})
    try:
        return str(json.loads(path.read_text(encoding='utf-8'))['campaign_id'])
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise InputError(
            f'{path} is corrupt ({err}); it identifies the campaign: restore it or'
            ' pass another --out folder'
        ) from err


def _new_session(folder: Path, argv: list[str]) -> int:
    """Claim the next free session number by creating sessions/sNNN.json exclusively."""
    sessions = folder / SESSIONS_DIR
    sessions.mkdir(exist_ok=True)
    taken = [int(p.stem[1:]) for p in sessions.glob('s*.json') if p.stem[1:].isdigit()]
    for number in range(max(taken, default=0) + 1, _MAX_SESSIONS + 1):
        info = {
            'session': f's{number:03d}',
            'started': iso_time(time.time()),
            'pid': os.getpid(),
            'host': socket.gethostname(),
            'argv': list(argv),
        }
        if _create_json(sessions / f's{number:03d}.json', info):
            return number
    raise InputError(f'{folder} already has {_MAX_SESSIONS} sessions: start a new campaign')
