"""Find recording files and read them through a reader chosen by file suffix.

The reader table maps a suffix to a function returning a `Recording` (JSON and MCAP bags).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from pathlib import Path

from foothold_msgs_py.run_files import (
    BAG_SUFFIX,
    PLAIN_RECORDING_SUFFIX,
    RECORDING_SUFFIX,
    RECORDING_SUFFIXES,
    run_stem,
    run_suffix,
)
from foothold_recorder.errors import FootholdRecorderError
from foothold_recorder.recording import Recording, read_recording
from foothold_recorder.terrain_binding import file_sha256  # noqa: F401 (identifies inputs)

RecordingReader = Callable[[Path], Recording]


def _read_bag(path: Path) -> Recording:
    """Rebuild a Recording from a run's bag (imported lazily: only bag inputs need it)."""
    from foothold_recorder.bag_recording import read_bag_as_recording

    return read_bag_as_recording(path)


_READERS: dict[str, RecordingReader] = {
    RECORDING_SUFFIX: read_recording,  # format 3: gzip JSON
    PLAIN_RECORDING_SUFFIX: read_recording,  # formats 1 and 2
    BAG_SUFFIX: _read_bag,
}
# Errors a reader may raise for a bad file: the file is skipped and reported, never fatal.
INPUT_ERRORS: tuple[type[BaseException], ...] = (FootholdRecorderError, OSError, ValueError)


def reader_for(path: Path) -> RecordingReader | None:
    """The reader registered for the file's suffix (.json.gz, .json, .mcap), or None."""
    suffix = run_suffix(path.name)
    return _READERS.get(suffix) if suffix is not None else None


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
                        f'unsupported file type "{"".join(path.suffixes) or path.name}"; readers '
                        f'exist for {", ".join(supported_suffixes())}',
                    )
                )
            else:
                found.add(path.resolve())
        else:
            skipped.append((str(path), 'no such file or directory'))
    # The recorder writes each run twice (JSON and MCAP): read the JSON, the bag only alone.
    found = {path for path in found if not _has_recording(path, found)}
    return sorted(found, key=str), skipped


def _has_recording(path: Path, found: set[Path]) -> bool:
    """True for a bag whose run's recording (any format) is among the inputs."""
    if not path.name.lower().endswith(BAG_SUFFIX):
        return False
    stem = run_stem(path.name)
    return any(path.with_name(f'{stem}{suffix}') in found for suffix in RECORDING_SUFFIXES)


def sibling_bag(path: Path) -> Path | None:
    """The bag next to a recording (`<run>.mcap` beside `<run>.json.gz`), None for a bag."""
    stem = run_stem(path.name)
    if stem is None or path.name.lower().endswith(BAG_SUFFIX):
        return None
    return path.with_name(f'{stem}{BAG_SUFFIX}')
