"""Find recording files and read them through a reader chosen by file suffix.

The reader table maps a suffix to a function returning a `Recording` (JSON and MCAP bags).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from pathlib import Path

from foothold_recorder.errors import FootholdRecorderError
from foothold_recorder.recording import Recording, read_recording
from foothold_recorder.terrain_binding import file_sha256  # noqa: F401 (identifies inputs)

RecordingReader = Callable[[Path], Recording]


def _read_bag(path: Path) -> Recording:
    """Rebuild a Recording from a run's bag (imported lazily: only bag inputs need it)."""
    from foothold_recorder.bag_recording import read_bag_as_recording

    return read_bag_as_recording(path)


_READERS: dict[str, RecordingReader] = {'.json': read_recording, '.mcap': _read_bag}
# Errors a reader may raise for a bad file: the file is skipped and reported, never fatal.
INPUT_ERRORS: tuple[type[BaseException], ...] = (FootholdRecorderError, OSError, ValueError)


def reader_for(path: Path) -> RecordingReader | None:
    """The reader registered for the file's suffix, or None."""
    return _READERS.get(path.suffix.lower())


def supported_suffixes() -> tuple[str, ...]:
    """Suffixes with a registered reader, sorted."""
    return tuple(sorted(_READERS))


def discover_inputs(
    paths: Iterable[str | os.PathLike[str]],
) -> tuple[list[Path], list[tuple[str, str]]]:
    """Expand files and folders (recursively) into sorted unique files with a known suffix.

    Returns (files, skipped) where skipped lists (path, reason) for unusable arguments.
    Hidden files (writers' temporaries such as `.run.json.x1y2.tmp`) are ignored.
    """
    found: set[Path] = set()
    skipped: list[tuple[str, str]] = []
    for given in paths:
        path = Path(given)
        if path.is_dir():
            for root, dirs, files in os.walk(path):
                dirs[:] = [d for d in dirs if not d.startswith('.')]
                for name in files:
                    candidate = Path(root) / name
                    if not name.startswith('.') and reader_for(candidate) is not None:
                        found.add(candidate.resolve())
        elif path.is_file():
            if reader_for(path) is None:
                skipped.append(
                    (
                        str(path),
                        f'unsupported file type "{path.suffix}"; readers '
                        f'exist for {", ".join(supported_suffixes())}',
                    )
                )
            else:
                found.add(path.resolve())
        else:
            skipped.append((str(path), 'no such file or directory'))
    # The recorder writes each run twice (JSON and MCAP): read the JSON, the bag only alone.
    found = {
        path
        for path in found
        if not (path.suffix.lower() == '.mcap' and path.with_suffix('.json') in found)
    }
    return sorted(found, key=str), skipped
