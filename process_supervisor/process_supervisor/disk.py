"""The campaign's disk: free space, the leftovers of lost runs, and what a campaign will need.

A run in progress lives under hidden names (`.<run>.mcap.partial`, `.<run>.json.gz.<x>.tmp`);
a graph that dies leaves them behind. Once no graph can still be writing them (the graph is
gone, or a new session holds the campaign lock) they are only lost space, so they are removed
and the space they held is reported (docs/process_supervisor.md, "A full disk").
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from foothold_msgs_py.run_files import HIDDEN_PREFIX

# A graph that dies while its file system has less than this free is taken to have died of
# the full disk, whatever its exit code: no run fits in it (a run's bag alone is more).
DISK_FULL_FREE_BYTES = 1024 * 1024
MEGABYTE = 1e6


@dataclass
class PartialsRemoved:
    """Hidden files of lost runs that were removed, and the space they held."""

    files: list[str] = field(default_factory=list)
    bytes: int = 0
    errors: list[str] = field(default_factory=list)

    def add(self, other: PartialsRemoved) -> None:
        """Fold another report into this one."""
        self.files += other.files
        self.bytes += other.bytes
        self.errors += other.errors


def remove_partials(folders: Iterable[Path]) -> PartialsRemoved:
    """Remove the hidden (temporary) files directly in each recordings folder."""
    report = PartialsRemoved()
    for folder in folders:
        try:
            entries = list(os.scandir(folder))
        except FileNotFoundError:
            continue
        for entry in entries:
            hidden = entry.name.startswith(HIDDEN_PREFIX)
            if not hidden or not entry.is_file(follow_symlinks=False):
                continue
            try:
                size = entry.stat(follow_symlinks=False).st_size
                os.unlink(entry.path)
            except FileNotFoundError:
                continue
            except OSError as err:
                report.errors.append(f'{entry.path}: {err.strerror or err}')
                continue
            report.files.append(entry.path)
            report.bytes += size
    return report


def free_bytes(path: Path) -> int:
    """Free bytes of the file system holding `path` (or its nearest existing parent)."""
    path = Path(path).absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    return shutil.disk_usage(path).free


def disk_looks_full(path: Path) -> bool:
    """True if the file system of `path` has less than DISK_FULL_FREE_BYTES free."""
    try:
        return free_bytes(path) < DISK_FULL_FREE_BYTES
    except OSError:
        return False


def megabytes(n_bytes: float) -> str:
    """'31.2 MB'; '2.40 GB' from 1 GB on; '12 kB' below 1 MB."""
    if n_bytes >= 1000 * MEGABYTE:
        return f'{n_bytes / 1e9:.2f} GB'
    if n_bytes < MEGABYTE:
        return f'{n_bytes / 1e3:.0f} kB'
    return f'{n_bytes / MEGABYTE:.1f} MB'


def disk_use(summary: dict[str, Any]) -> dict[str, Any]:
    """What campaign.json states of the disk: bytes of the recordings and per foothold."""
    recordings = summary.get('recordings', {})
    return {
        'bytes_on_disk': summary.get('bytes_on_disk', 0),
        'bytes_in_whole_runs': recordings.get('bytes_complete', 0),
        'footholds': summary.get('footholds', 0),
        'bytes_per_foothold': summary.get('bytes_per_foothold', 0.0),
    }
