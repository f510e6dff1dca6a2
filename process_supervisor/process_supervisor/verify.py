"""Check the recordings of a campaign: every final file whole, temporary names only partial."""

from __future__ import annotations

import gzip
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from foothold_msgs_py.run_files import (
    BAG_SUFFIX,
    HIDDEN_PREFIX,
    MCAP_MAGIC,  # noqa: F401 (re-exported: tests write bags with it)
    bag_is_whole,
    recording_suffix,
    run_stem,
)

MCAP_SUFFIX = BAG_SUFFIX
PARTIAL_MARK = '.partial'
GZIP_MAGIC = b'\x1f\x8b'
RecordingReader = Callable[[Path], Any]


@dataclass
class RecordingsReport:
    """Counts and problems found under a recordings folder."""

    runs_complete: int = 0
    footholds: int = 0  # footholds in the whole JSON recordings (what the dataset gets)
    json_files: int = 0
    mcap_files: int = 0
    partial_files: list[str] = field(default_factory=list)
    corrupt: list[str] = field(default_factory=list)
    unpaired: list[str] = field(default_factory=list)
    bytes_complete: int = 0  # size of the JSON and MCAP files of the whole runs
    bytes_partial: int = 0  # size of the hidden files of runs in progress or lost
    footholds_complete: int = 0  # footholds of the whole runs (bytes_complete holds them)

    @property
    def bytes_per_foothold(self) -> float:
        """Disk a foothold costs with both formats: whole runs' bytes over their footholds."""
        return self.bytes_complete / self.footholds_complete if self.footholds_complete else 0.0

    @property
    def verified(self) -> bool:
        """True if every file under a final name is whole (partials are runs lost, not bad)."""
        return not self.corrupt

    def to_json(self) -> dict[str, Any]:
        """Plain values for summary.json."""
        return {
            'runs_complete': self.runs_complete,
            'footholds': self.footholds,
            'json_files': self.json_files,
            'mcap_files': self.mcap_files,
            'partial_files': len(self.partial_files),
            'corrupt': self.corrupt,
            'unpaired': self.unpaired,
            'verified': self.verified,
            'bytes_complete': self.bytes_complete,
            'bytes_partial': self.bytes_partial,
            'bytes_per_foothold': round(self.bytes_per_foothold, 1),
        }


def read_recording_file(path: Path) -> Any:
    """Read a recording with foothold_recorder's reader if importable, else as (gzip) JSON."""
    try:
        from foothold_recorder.recording import read_recording
    except ImportError:
        data = path.read_bytes()
        return json.loads(gzip.decompress(data) if data[:2] == GZIP_MAGIC else data)
    return read_recording(path)


def foothold_count(recording: Any) -> int:
    """Footholds of a recording read by foothold_recorder, or of its plain JSON."""
    footholds = getattr(recording, 'footholds', None)
    if footholds is None and isinstance(recording, dict) and len(recording) == 1:
        body = next(iter(recording.values()))
        footholds = body.get('footholds') if isinstance(body, dict) else None
    return len(footholds) if isinstance(footholds, (dict, list, tuple)) else 0


def mcap_whole(path: Path) -> bool:
    """An MCAP file starts and ends with the magic; a cut one lacks the trailing magic."""
    return bag_is_whole(path)


def verify_recordings(root: Path, reader: RecordingReader | None = None) -> RecordingsReport:
    """Verify every recording under root (all worker folders) with reader (default: ours)."""
    read = reader or read_recording_file
    report = RecordingsReport()
    if not root.exists():
        return report
    json_stems: set[Path] = set()
    mcap_stems: set[Path] = set()
    sizes: dict[Path, int] = {}
    run_footholds: dict[Path, int] = {}
    for path in sorted(p for p in root.rglob('*') if p.is_file()):
        if path.name.startswith(HIDDEN_PREFIX) or PARTIAL_MARK in path.name:
            report.partial_files.append(str(path))
            report.bytes_partial += _size(path)
            continue
        name = run_stem(path.name)
        if name is None:
            continue
        stem = path.with_name(name)
        sizes[stem] = sizes.get(stem, 0) + _size(path)
        if recording_suffix(path.name) is not None:
            report.json_files += 1
            try:
                recording = read(path)
                json_stems.add(stem)
            except Exception as err:  # noqa: BLE001 - any reader failure is a bad file
                report.corrupt.append(f'{path}: {type(err).__name__}: {err}')
            else:
                run_footholds[stem] = foothold_count(recording)
        else:
            report.mcap_files += 1
            if mcap_whole(path):
                mcap_stems.add(stem)
            else:
                report.corrupt.append(f'{path}: not a whole MCAP file (magic missing)')
    report.footholds = sum(run_footholds.values())
    whole = json_stems & mcap_stems
    report.runs_complete = len(whole)
    report.bytes_complete = sum(sizes[stem] for stem in whole)
    report.footholds_complete = sum(run_footholds[stem] for stem in whole)
    report.unpaired = sorted(str(s) for s in json_stems ^ mcap_stems)
    return report


def _size(path: Path) -> int:
    """Bytes of a file, 0 if it went meanwhile."""
    try:
        return path.stat().st_size
    except FileNotFoundError:
        return 0
