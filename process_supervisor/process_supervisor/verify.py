"""Check the recordings of a campaign: every final file whole, temporary names only partial."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

JSON_SUFFIX = '.json'
MCAP_SUFFIX = '.mcap'
PARTIAL_MARK = '.partial'
MCAP_MAGIC = b'\x89MCAP0\r\n'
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
        }


def read_recording_file(path: Path) -> Any:
    """Read a recording with foothold_recorder's reader if importable, else as plain JSON."""
    try:
        from foothold_recorder.recording import read_recording
    except ImportError:
        with open(path, encoding='utf-8') as file:
            return json.load(file)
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
    size = path.stat().st_size
    if size < 2 * len(MCAP_MAGIC):
        return False
    with open(path, 'rb') as file:
        head = file.read(len(MCAP_MAGIC))
        file.seek(-len(MCAP_MAGIC), 2)
        return head == MCAP_MAGIC and file.read() == MCAP_MAGIC


def verify_recordings(root: Path, reader: RecordingReader | None = None) -> RecordingsReport:
    """Verify every recording under root (all worker folders) with reader (default: ours)."""
    read = reader or read_recording_file
    report = RecordingsReport()
    if not root.exists():
        return report
    json_stems, mcap_stems = set(), set()
    for path in sorted(p for p in root.rglob('*') if p.is_file()):
        if path.name.startswith('.') or PARTIAL_MARK in path.name:
            report.partial_files.append(str(path))
            continue
        stem = path.with_suffix('')
        if path.suffix == JSON_SUFFIX:
            report.json_files += 1
            try:
                recording = read(path)
                json_stems.add(stem)
            except Exception as err:  # noqa: BLE001 - any reader failure is a bad file
                report.corrupt.append(f'{path}: {type(err).__name__}: {err}')
            else:
                report.footholds += foothold_count(recording)
        elif path.suffix == MCAP_SUFFIX:
            report.mcap_files += 1
            if mcap_whole(path):
                mcap_stems.add(stem)
            else:
                report.corrupt.append(f'{path}: not a whole MCAP file (magic missing)')
    report.runs_complete = len(json_stems & mcap_stems)
    report.unpaired = sorted(str(s) for s in json_stems ^ mcap_stems)
    return report
