"""A full disk is its own failure: the exit code a node gives and how it is recognised.

A graph process that cannot write because its file system is full discards the run in
progress (its hidden files too) and exits with DISK_FULL_EXIT_CODE. The process supervisor
does not restart a graph that exits so: a restart would only fill the disk again
(docs/process_supervisor.md, "A full disk").
"""

from __future__ import annotations

import errno

# The exit code of a graph process that stopped on a full disk: errno ENOSPC's number, so the
# code says what happened; no node exits with 28 for another reason.
DISK_FULL_EXIT_CODE = errno.ENOSPC
DISK_FULL_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT})


def is_disk_full(err: BaseException) -> bool:
    """True if `err` (or an error it was raised from) says the disk or the quota is full."""
    seen: set[int] = set()
    while err is not None and id(err) not in seen:
        seen.add(id(err))
        if isinstance(err, OSError) and err.errno in DISK_FULL_ERRNOS:
            return True
        err = err.__cause__ or err.__context__
    return False
