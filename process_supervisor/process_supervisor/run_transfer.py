"""Files that travel between machines in chunks, checked by sha256, landed atomically.

Plain Python: `put` turns bytes into a handle (ray.put on a Ray node) and `get` turns a handle
back into bytes (ray.get on the driver), so this module is tested without a cluster. Finished
runs go node -> driver this way; terrains and the DDS profile go driver -> node.
"""

from __future__ import annotations

import contextlib
import hashlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from foothold_msgs_py.atomic_file import AtomicFile, FinalNameTakenError, publish
from foothold_msgs_py.run_files import RECORDING_SUFFIXES, recording_suffix
from process_supervisor.errors import ProcessSupervisorError
from process_supervisor.verify import (
    MCAP_SUFFIX,
    PARTIAL_MARK,
    RecordingReader,
    foothold_count,
    mcap_whole,
    read_recording_file,
)

# Objects in Ray's store stay well below its limits and the driver never holds a whole run
# twice in memory; a recording of a few minutes is a few MB.
DEFAULT_CHUNK_BYTES = 8 * 1024 * 1024
_HASH_BLOCK_BYTES = 1024 * 1024
RUN_SUFFIXES = (*RECORDING_SUFFIXES, MCAP_SUFFIX)

Put = Callable[[bytes], Any]
Get = Callable[[Sequence[Any]], list[bytes]]


class TransferError(ProcessSupervisorError):
    """A shipped file arrived different from what was sent (size or sha256)."""


@dataclass(frozen=True)
class ShippedFile:
    """One file in transit: its name, size, sha256 and the handles of its chunks."""

    name: str
    size_bytes: int
    sha256: str
    chunks: tuple[Any, ...]


@dataclass(frozen=True)
class RunOffer:
    """A finished run on a node (its .json and .mcap), ready for the driver to fetch."""

    stem: str
    files: tuple[ShippedFile, ...]


def sha256_of(path: Path) -> str:
    """Hex sha256 of a file, read in blocks."""
    digest = hashlib.sha256()
    with open(path, 'rb') as file:
        while block := file.read(_HASH_BLOCK_BYTES):
            digest.update(block)
    return digest.hexdigest()


def ship_file(path: Path, put: Put, chunk_bytes: int = DEFAULT_CHUNK_BYTES) -> ShippedFile:
    """Hash a file and hand its chunks to put()."""
    digest = hashlib.sha256()
    chunks = []
    size = 0
    with open(path, 'rb') as file:
        while block := file.read(chunk_bytes):
            digest.update(block)
            size += len(block)
            chunks.append(put(block))
    if not chunks:
        chunks.append(put(b''))
    return ShippedFile(path.name, size, digest.hexdigest(), tuple(chunks))


def land_file(shipped: ShippedFile, target_dir: Path, get: Get) -> Path:
    """Write a shipped file under target_dir: temporary name, fsync, check sha256, rename.

    An existing file with the same sha256 is kept (a resend after a lost acknowledgement, or
    another slot of the same node landing the same terrain at the same time); one with other
    content is never overwritten.
    """
    target = target_dir / shipped.name
    if target.exists():
        if sha256_of(target) == shipped.sha256:
            return target
        raise TransferError(
            f'{target} exists with other content than the incoming'
            f' {shipped.name} (sha256 {shipped.sha256[:12]}); kept the old file'
        )
    target_dir.mkdir(parents=True, exist_ok=True)
    landing = AtomicFile(target)
    digest = hashlib.sha256()
    size = 0
    try:
        for chunk in shipped.chunks:
            data = get([chunk])[0]
            digest.update(data)
            size += len(data)
            landing.file.write(data)
        if size != shipped.size_bytes or digest.hexdigest() != shipped.sha256:
            raise TransferError(
                f'{shipped.name} arrived with {size} bytes, sha256 {digest.hexdigest()[:12]};'
                f' sent {shipped.size_bytes} bytes, sha256 {shipped.sha256[:12]}'
            )
        landing.commit()
    except FinalNameTakenError as err:
        # Two slots of one node land the same terrain at once: the other one's copy will do.
        if sha256_of(target) == shipped.sha256:
            return target
        raise TransferError(
            f'{target} appeared with other content while landing {shipped.name}; kept it'
        ) from err
    finally:
        landing.abort()
    return target


def finished_runs(recordings_dir: Path) -> list[str]:
    """Stems of runs whose .json and .mcap both have their final names, oldest name first."""
    if not recordings_dir.is_dir():
        return []
    names = {
        p.name
        for p in recordings_dir.iterdir()
        if p.is_file() and not p.name.startswith('.') and PARTIAL_MARK not in p.name
    }
    stems = {
        name[: -len(suffix)] for name in names if (suffix := recording_suffix(name)) is not None
    }
    return sorted(s for s in stems if f'{s}{MCAP_SUFFIX}' in names)


def offer_run(
    recordings_dir: Path, stem: str, put: Put, chunk_bytes: int = DEFAULT_CHUNK_BYTES
) -> RunOffer:
    """Ship both files of a finished run (MCAP first: the JSON names the run as whole)."""
    recording = next(
        recordings_dir / f'{stem}{suffix}'
        for suffix in RECORDING_SUFFIXES
        if (recordings_dir / f'{stem}{suffix}').is_file()
    )
    files = tuple(
        ship_file(path, put, chunk_bytes)
        for path in (recordings_dir / f'{stem}{MCAP_SUFFIX}', recording)
    )
    return RunOffer(stem, files)


def discard_run(recordings_dir: Path, stem: str) -> None:
    """Remove a run the driver has (JSON first, so a half-removed run is never offered)."""
    for suffix in RUN_SUFFIXES:
        with contextlib.suppress(FileNotFoundError):
            (recordings_dir / f'{stem}{suffix}').unlink()


def receive_run(
    offer: RunOffer,
    target_dir: Path,
    staging_dir: Path,
    get: Get,
    reader: RecordingReader | None = None,
) -> int:
    """Land a run under target_dir after checking it as verify.py does; its footholds.

    The files are checked in staging_dir first (outside the recordings tree, so a driver
    that dies mid-transfer leaves nothing that looks whole), so a bad run never gets a final
    name.
    """
    for shipped in offer.files:  # left by a driver that died mid-transfer
        (staging_dir / shipped.name).unlink(missing_ok=True)
    landed = [land_file(shipped, staging_dir, get) for shipped in offer.files]
    try:
        footholds = _check_run(landed, reader or read_recording_file)
        target_dir.mkdir(parents=True, exist_ok=True)
        for path in landed:  # MCAP first, JSON last: verify pairs them by name
            final = target_dir / path.name
            try:
                publish(path, final)  # never overwrites, even in a race
            except FinalNameTakenError:
                if sha256_of(final) != sha256_of(path):
                    raise TransferError(
                        f'{final} exists with other content; kept the old file'
                    ) from None
    finally:
        for path in landed:
            with contextlib.suppress(FileNotFoundError):
                path.unlink()
    return footholds


def _check_run(paths: Sequence[Path], read: RecordingReader) -> int:
    """Footholds of a landed run; TransferError if its MCAP or JSON is not whole."""
    footholds = 0
    for path in paths:
        if path.suffix == MCAP_SUFFIX and not mcap_whole(path):
            raise TransferError(f'{path.name}: not a whole MCAP file (magic missing)')
        if recording_suffix(path.name) is not None:
            try:
                footholds = foothold_count(read(path))
            except Exception as err:  # noqa: BLE001 - any reader failure is a bad file
                raise TransferError(f'{path.name}: {type(err).__name__}: {err}') from err
    return footholds
