"""The names of a run's files: one contract for the recorder, the process supervisor, the dataset.

A run `<run_id>` is two files in its recordings folder: the recording (thesis JSON, gzip since
recording format 3; plain `.json` before, and from stand-in recorders) and the bag (MCAP).
While a file is written it has a hidden name (`.<name>.partial`, `.<name>.<random>.tmp`);
only whole files carry a final name (docs/recording_format.md).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

RECORDING_SUFFIX = '.json.gz'  # format 3: the JSON document, gzip-compressed
PLAIN_RECORDING_SUFFIX = '.json'  # formats 1 and 2: the same document, uncompressed
RECORDING_SUFFIXES = (RECORDING_SUFFIX, PLAIN_RECORDING_SUFFIX)  # longest first
BAG_SUFFIX = '.mcap'
RUN_SUFFIXES = (*RECORDING_SUFFIXES, BAG_SUFFIX)
HIDDEN_PREFIX = '.'  # temporaries (.partial, .tmp) are hidden files


def recording_suffix(name: str) -> str | None:
    """'.json.gz' or '.json' if `name` is a recording's file name, else None."""
    lowered = name.lower()
    return next((s for s in RECORDING_SUFFIXES if lowered.endswith(s)), None)


def run_suffix(name: str) -> str | None:
    """The run-file suffix of `name` (recording or bag), or None."""
    lowered = name.lower()
    return next((s for s in RUN_SUFFIXES if lowered.endswith(s)), None)


def run_stem(name: str) -> str | None:
    """`<run_id>` of a run file's name (recording or bag), or None for any other name."""
    suffix = run_suffix(name)
    return name[: -len(suffix)] if suffix is not None else None


def is_recording(name: str) -> bool:
    """True for a finished recording's name (not hidden, a recording suffix)."""
    return not name.startswith(HIDDEN_PREFIX) and recording_suffix(name) is not None


def recording_path(folder: str | os.PathLike[str], run_id: str) -> Path:
    """Where the recorder writes run `run_id`'s recording."""
    return Path(folder) / f'{run_id}{RECORDING_SUFFIX}'


def bag_path(folder: str | os.PathLike[str], run_id: str) -> Path:
    """Where the recorder writes run `run_id`'s bag."""
    return Path(folder) / f'{run_id}{BAG_SUFFIX}'


def recording_of(folder: str | os.PathLike[str], run_id: str) -> Path | None:
    """The recording of `run_id` in `folder` in any format (newest first), or None."""
    for suffix in RECORDING_SUFFIXES:
        path = Path(folder) / f'{run_id}{suffix}'
        if path.is_file():
            return path
    return None


def find_recordings(folder: str | os.PathLike[str], pattern: str = '*') -> Iterator[Path]:
    """Finished recordings `<pattern><suffix>` directly in `folder`, sorted by name."""
    folder = Path(folder)
    found = {p for suffix in RECORDING_SUFFIXES for p in folder.glob(f'{pattern}{suffix}')}
    yield from sorted(p for p in found if is_recording(p.name))


# An MCAP file starts and ends with this magic; its writer's finish() writes the closing one
# last, so a bag cut by a crash or a full disk lacks it (MCAP specification, "Magic").
MCAP_MAGIC = b'\x89MCAP0\r\n'


def bag_is_whole(path: str | os.PathLike[str]) -> bool:
    """True if the file starts and ends with the MCAP magic (a cut bag lacks the closing one)."""
    with open(path, 'rb') as stream:
        head = stream.read(len(MCAP_MAGIC))
        size = stream.seek(0, os.SEEK_END)
        if size < 2 * len(MCAP_MAGIC):
            return False
        stream.seek(size - len(MCAP_MAGIC))
        return head == MCAP_MAGIC and stream.read() == MCAP_MAGIC
