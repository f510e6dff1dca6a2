"""Machine-wide leases of ROS_DOMAIN_IDs, so concurrent graphs never share a domain.

Two campaigns (or a campaign and a test run) on one machine would otherwise both use the
default domains and talk to each other's nodes. A lease is an exclusive fcntl lock on
`<lease_dir>/<domain_id>.lock`: the kernel drops it when the holder exits, even on SIGKILL,
so a crashed supervisor never leaves a domain taken.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path

from process_supervisor.errors import InputError

DEFAULT_LEASE_DIR = Path(tempfile.gettempdir()) / 'foothold_ros_domains'
# Fast DDS computes ports from the domain id; ids above 232 overflow the port range.
MAX_DOMAIN_ID = 232


class DomainLease:
    """One leased domain id; `release()` (or the holder's exit) frees it."""

    def __init__(self, domain_id: int, fd: int) -> None:
        self.domain_id = domain_id
        self._fd: int | None = fd

    def release(self) -> None:
        """Free the domain for other processes; idempotent."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def try_lease(domain_id: int, lease_dir: Path = DEFAULT_LEASE_DIR) -> DomainLease | None:
    """Lease `domain_id` if no other process holds it, else None."""
    lease_dir.mkdir(parents=True, exist_ok=True)
    fd = os.open(lease_dir / f'{domain_id}.lock', os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    return DomainLease(domain_id, fd)


def lease_domains(
    count: int, first: int, lease_dir: Path = DEFAULT_LEASE_DIR, last: int = MAX_DOMAIN_ID
) -> list[DomainLease]:
    """Lease `count` free domain ids, trying `first`, `first + 1`, ... up to `last`."""
    leases: list[DomainLease] = []
    for domain_id in range(first, last + 1):
        lease = try_lease(domain_id, lease_dir)
        if lease is not None:
            leases.append(lease)
            if len(leases) == count:
                return leases
    for lease in leases:
        lease.release()
    raise InputError(
        f'only {len(leases)} of {count} ROS domain ids free in {first}..{last}: other graphs '
        f'on this machine hold the rest (leases in {lease_dir}); stop some or pass another '
        '--domain-id-base'
    )
