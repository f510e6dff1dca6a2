"""Domain leases: a domain held by another process is skipped, and freed when it dies."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

from process_supervisor.domain_lease import lease_domains, try_lease
from process_supervisor.errors import InputError

HOLD = """
import sys, time
from pathlib import Path
from process_supervisor.domain_lease import try_lease
lease = try_lease(int(sys.argv[1]), Path(sys.argv[2]))
print('held' if lease else 'taken', flush=True)
time.sleep(60)
"""


def hold_in_child(domain_id: int, lease_dir: Path) -> subprocess.Popen:
    child = subprocess.Popen(
        [sys.executable, '-c', HOLD, str(domain_id), str(lease_dir)],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert child.stdout is not None and child.stdout.readline().strip() == 'held'
    return child


def test_a_domain_held_elsewhere_is_skipped(tmp_path: Path) -> None:
    child = hold_in_child(40, tmp_path)
    try:
        assert [lease.domain_id for lease in lease_domains(2, 40, tmp_path)] == [41, 42]
    finally:
        child.kill()
        child.wait()


def test_a_killed_holder_frees_its_domain(tmp_path: Path) -> None:
    child = hold_in_child(50, tmp_path)
    assert try_lease(50, tmp_path) is None
    child.send_signal(signal.SIGKILL)
    child.wait()
    assert try_lease(50, tmp_path) is not None


def test_release_frees_the_domain_in_this_process_too(tmp_path: Path) -> None:
    (lease,) = lease_domains(1, 60, tmp_path)
    lease.release()
    lease.release()  # idempotent
    assert lease_domains(1, 60, tmp_path)[0].domain_id == 60


def test_too_few_free_domains_is_a_clear_error(tmp_path: Path) -> None:
    held = lease_domains(2, 231, tmp_path)
    with pytest.raises(InputError, match='only 0 of 1 ROS domain ids free in 231..232'):
        lease_domains(1, 231, tmp_path)
    assert len(held) == 2
