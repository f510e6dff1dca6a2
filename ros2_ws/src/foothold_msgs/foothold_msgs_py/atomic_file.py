"""The one way Foothold writes a file: whole under its final name, or not at all.

A writer fills a temporary file in the same folder (mode per file_mode.py), fsyncs it, then
publishes it: a hard link that fails if the final name exists (never overwrite, race-free),
or a rename over it when overwriting was asked for; then the folder is fsynced so the name
survives a power cut. Streamed writers (HDF5, MCAP) use `atomic_path` or `AtomicFile`.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from foothold_msgs_py.file_mode import give_usual_mode

TEMP_SUFFIX = '.tmp'
# link() errors that mean "this file system has no hard links", not "the name is taken"
_NO_LINK_ERRNOS = frozenset(
    {errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK}
)


class FinalNameTakenError(FileExistsError):
    """The final name exists (or appeared while writing) and overwriting was not asked."""


def fsync_path(path: str | os.PathLike[str]) -> None:
    """fsync a file or folder by name."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def new_temp_beside(final: str | os.PathLike[str]) -> Path:
    """Create an empty temporary file next to `final` (usual mode) and return its name."""
    final = Path(final)
    fd, name = tempfile.mkstemp(prefix=f'.{final.name}.', suffix=TEMP_SUFFIX, dir=final.parent)
    try:
        give_usual_mode(fd)  # mkstemp makes 0600; the file-mode policy is open()'s
    finally:
        os.close(fd)
    return Path(name)


def refuse_existing(final: str | os.PathLike[str]) -> None:
    """Fail early (before a long write) if `final` exists; publish() checks again, atomically."""
    if os.path.lexists(final):
        raise FinalNameTakenError(
            f'{final} exists; it is never overwritten. Choose another name or remove it.'
        )


def publish(
    tmp: str | os.PathLike[str],
    final: str | os.PathLike[str],
    *,
    replace: bool = False,
    durable: bool = True,
) -> Path:
    """Give the (fsynced) temporary `tmp` the name `final`, then fsync the folder.

    replace=False links (fails with FinalNameTakenError if `final` exists, even in a race, and
    leaves `tmp` in place for the caller to keep or remove); replace=True renames over it.
    durable=False skips the folder fsync (see AtomicFile).
    """
    tmp, final = Path(tmp), Path(final)
    if replace:
        os.replace(tmp, final)
    else:
        try:
            os.link(tmp, final)
        except FileExistsError as err:
            raise FinalNameTakenError(
                f'{final} exists (another writer published it first); it is never overwritten.'
            ) from err
        except OSError as err:
            if err.errno not in _NO_LINK_ERRNOS:
                raise
            # no hard links here (some network/FUSE mounts): check, then rename (racy)
            refuse_existing(final)
            os.rename(tmp, final)
        else:
            tmp.unlink()
    if durable:
        fsync_path(final.parent)
    return final


@contextlib.contextmanager
def atomic_path(
    final: str | os.PathLike[str], *, replace: bool = False, start_from_final: bool = False
) -> Iterator[Path]:
    """Yield a temporary path for a writer that opens files by name (h5py, torch.save).

    On a normal exit the temporary is fsynced and published; on an exception it is removed.
    start_from_final=True copies the existing final file first (appending to a copy).
    """
    final = Path(final)
    if not replace:
        refuse_existing(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = new_temp_beside(final)
    try:
        if start_from_final:
            shutil.copyfile(final, tmp)
        yield tmp
        fsync_path(tmp)
        publish(tmp, final, replace=replace)
    finally:
        tmp.unlink(missing_ok=True)


class AtomicFile:
    """An open temporary file with open/commit/abort, for writers that stream over time.

    durable=False leaves out both fsyncs: readers still see the old or the new file whole, but
    a power cut may lose the new one. Only for files rewritten every second or so whose loss
    costs nothing (the robot supervisor's status file: two fsyncs cost ~6 ms of CPU).
    """

    def __init__(
        self,
        final: str | os.PathLike[str],
        *,
        binary: bool = True,
        replace: bool = False,
        durable: bool = True,
    ) -> None:
        self.final = Path(final)
        self.replace = replace
        self.durable = durable
        if not replace:
            refuse_existing(self.final)
        self.tmp = new_temp_beside(self.final)
        mode, encoding = ('r+b', None) if binary else ('r+', 'utf-8')
        self.file: IO[Any] = open(self.tmp, mode, encoding=encoding)  # noqa: SIM115
        self.committed = False

    def commit(self) -> Path:
        """Flush, fsync, close and publish; on failure the temporary is removed. Idempotent."""
        if self.committed:
            return self.final
        try:
            self.file.flush()
            if self.durable:
                os.fsync(self.file.fileno())
            self.file.close()
            publish(self.tmp, self.final, replace=self.replace, durable=self.durable)
        except BaseException:
            self.abort()
            raise
        self.committed = True
        return self.final

    def abort(self) -> None:
        """Close and remove the temporary; nothing appears under the final name. Idempotent."""
        if not self.file.closed:
            # A full disk cannot take the buffered rest: close fails, the temporary goes anyway.
            with contextlib.suppress(OSError):
                self.file.close()
        if not self.committed:
            self.tmp.unlink(missing_ok=True)

    def __enter__(self) -> IO[Any]:
        return self.file

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.abort()


def write_bytes(
    final: str | os.PathLike[str], data: bytes, *, replace: bool = False, durable: bool = True
) -> Path:
    """Write `data` to `final` atomically (durable=False: see AtomicFile)."""
    Path(final).parent.mkdir(parents=True, exist_ok=True)
    with AtomicFile(final, replace=replace, durable=durable) as out:
        out.write(data)
    return Path(final)


def write_text(
    final: str | os.PathLike[str], text: str, *, replace: bool = False, durable: bool = True
) -> Path:
    """Write UTF-8 `text` to `final` atomically."""
    return write_bytes(final, text.encode('utf-8'), replace=replace, durable=durable)


def write_json(
    final: str | os.PathLike[str],
    payload: Any,
    *,
    replace: bool = False,
    durable: bool = True,
    **dumps_kwargs: Any,
) -> Path:
    """Write `payload` as one JSON document (plus newline) atomically."""
    text = json.dumps(payload, **dumps_kwargs) + '\n'
    return write_text(final, text, replace=replace, durable=durable)
