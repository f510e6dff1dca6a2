"""Remove the Fast DDS shared-memory files that only dead processes used (never live ones).

Fast DDS (SHM transport) leaves, per segment, `fastrtps_<id>` and its lock file `<name>_el`;
per port, `fastrtps_port<N>`, its lock `fastrtps_port<N>_el` / `_sl` and the semaphore
`sem.fastrtps_port<N>_mutex`. A killed process leaves them behind and /dev/shm fills up.

A group of files (same base name) is removed only if all of these hold:
- no live process has any of its files open (/proc/*/fd) or mapped (/proc/*/maps), compared
  by device and inode, so path aliases and bind mounts cannot fool it;
- none of its lock files is locked (flock, as `fastdds shm clean` checks; flock is kernel-wide
  and so also sees processes this user cannot inspect);
- every file is older than min_age_s (a file being created is not yet mapped);
- if it has no lock file, every process on the machine could be inspected.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import stat
import time
from dataclasses import dataclass, field
from pathlib import Path

from process_supervisor.config import DEFAULT_SHM_DIR, DEFAULT_SHM_MIN_AGE_S

FASTDDS_PREFIXES = ('fastrtps_', 'fastdds_')
SEMAPHORE_PREFIX = 'sem.'
LOCK_SUFFIXES = ('_el', '_sl')
MUTEX_SUFFIX = '_mutex'
_DELETED = ' (deleted)'
PROC_ROOT = Path('/proc')


@dataclass(frozen=True)
class ShmFile:
    """One candidate file with the identity used to match it against processes."""

    name: str
    path: Path
    device: int
    inode: int
    age_s: float

    @property
    def is_lock(self) -> bool:
        """True for a Fast DDS lock file (`_el` exclusive, `_sl` shared)."""
        return self.name.endswith(LOCK_SUFFIXES)


@dataclass
class ShmCleanupReport:
    """What one cleanup pass found; names are group base names unless said otherwise."""

    removed_files: list[str] = field(default_factory=list)
    in_use: list[str] = field(default_factory=list)
    too_young: list[str] = field(default_factory=list)
    unknown: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    uninspectable_processes: int = 0


def group_name(file_name: str) -> str | None:
    """Base name shared by a segment/port and its lock and mutex files; None if not Fast DDS."""
    name = file_name.removeprefix(SEMAPHORE_PREFIX)
    if not name.startswith(FASTDDS_PREFIXES):
        return None
    for suffix in (*LOCK_SUFFIXES, MUTEX_SUFFIX):
        if name.endswith(suffix):
            return name.removesuffix(suffix)
    return name


def _candidates(shm_dir: Path, now_wall: float) -> dict[str, list[ShmFile]]:
    """Regular Fast DDS files of shm_dir grouped by base name (symlinks are ignored)."""
    groups: dict[str, list[ShmFile]] = {}
    with contextlib.suppress(FileNotFoundError), os.scandir(shm_dir) as entries:
        for entry in entries:
            base = group_name(entry.name)
            if base is None:
                continue
            try:
                info = entry.stat(follow_symlinks=False)
            except FileNotFoundError:
                continue
            if not stat.S_ISREG(info.st_mode):
                continue
            age_s = now_wall - max(info.st_mtime, info.st_ctime)
            item = ShmFile(entry.name, Path(entry.path), info.st_dev, info.st_ino, age_s)
            groups.setdefault(base, []).append(item)
    return groups


def _maps_inodes(pid_dir: Path, names: set[str]) -> set[tuple[int, int]]:
    """(device, inode) of the candidate files that one process maps."""
    found = set()
    with open(pid_dir / 'maps', encoding='utf-8', errors='replace') as maps:
        for line in maps:
            parts = line.split(maxsplit=5)
            if len(parts) < 6:
                continue
            path = parts[5].rstrip('\n').removesuffix(_DELETED)
            if os.path.basename(path) not in names:
                continue
            major, minor = (int(x, 16) for x in parts[3].split(':'))
            found.add((os.makedev(major, minor), int(parts[4])))
    return found


def _fd_inodes(pid_dir: Path, names: set[str]) -> set[tuple[int, int]]:
    """(device, inode) of the candidate files that one process has open."""
    found = set()
    fd_dir = pid_dir / 'fd'
    for fd in os.listdir(fd_dir):
        link = fd_dir / fd
        try:
            target = os.readlink(link).removesuffix(_DELETED)
            if os.path.basename(target) not in names:
                continue
            info = os.stat(link)
        except (FileNotFoundError, ProcessLookupError):
            continue
        found.add((info.st_dev, info.st_ino))
    return found


def files_in_use(names: set[str], proc_root: Path = PROC_ROOT) -> tuple[set[tuple[int, int]], int]:
    """(device, inode) of candidate files open or mapped by any process; uninspectable count."""
    in_use: set[tuple[int, int]] = set()
    uninspectable = 0
    for entry in os.scandir(proc_root):
        if not entry.name.isdigit():
            continue
        pid_dir = Path(entry.path)
        try:
            in_use |= _maps_inodes(pid_dir, names)
            in_use |= _fd_inodes(pid_dir, names)
        except (FileNotFoundError, ProcessLookupError):
            continue  # exited meanwhile
        except PermissionError:
            uninspectable += 1
    return in_use, uninspectable


def _lock_all(locks: list[ShmFile]) -> list[int] | None:
    """Take every lock file exclusively (non-blocking); None if any is held by a process."""
    held: list[int] = []
    for lock in locks:
        try:
            fd = os.open(lock.path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
        except FileNotFoundError:
            continue
        held.append(fd)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            _release(held)
            return None
    return held


def _release(fds: list[int]) -> None:
    """Close lock descriptors (which releases the locks)."""
    for fd in fds:
        os.close(fd)


def clean_dead_shm_files(
    shm_dir: Path = DEFAULT_SHM_DIR,
    *,
    min_age_s: float = DEFAULT_SHM_MIN_AGE_S,
    proc_root: Path = PROC_ROOT,
) -> ShmCleanupReport:
    """Remove the Fast DDS file groups in shm_dir that no live process uses (see module doc)."""
    report = ShmCleanupReport()
    groups = _candidates(shm_dir, time.time())
    if not groups:
        return report
    names = {item.name for files in groups.values() for item in files}
    in_use, report.uninspectable_processes = files_in_use(names, proc_root)
    for base, files in sorted(groups.items()):
        if any((item.device, item.inode) in in_use for item in files):
            report.in_use.append(base)
            continue
        if any(item.age_s < min_age_s for item in files):
            report.too_young.append(base)
            continue
        locks = [item for item in files if item.is_lock]
        if not locks and report.uninspectable_processes:
            report.unknown.append(base)
            continue
        held = _lock_all(locks)
        if held is None:
            report.in_use.append(base)
            continue
        try:
            for item in files:
                try:
                    item.path.unlink()
                    report.removed_files.append(item.name)
                except FileNotFoundError:
                    continue
                except OSError as err:
                    report.errors.append(f'{item.path}: {err.strerror}')
        finally:
            _release(held)
    return report
