"""Start real node processes as one graph on their own ROS domain, and tear them down."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from process_supervisor.domain_lease import lease_domains
from process_supervisor.ros_environment import ros_environment

# Test graphs lease their domains machine-wide (process_supervisor.domain_lease), from 100
# up, so a test run never talks to a campaign or another test run on the same machine.
TEST_DOMAIN_FIRST = 100
STOP_GRACE_S = 5.0


class GraphHarness:
    """Processes of one graph; each in its own process group, logs under `log_dir`."""

    def __init__(self, log_dir: Path, domain_id: int | None = None) -> None:
        self.log_dir = log_dir
        self._lease = lease_domains(1, TEST_DOMAIN_FIRST)[0] if domain_id is None else None
        self.domain_id = self._lease.domain_id if self._lease is not None else domain_id
        self.env = ros_environment(self.domain_id)
        self.processes: dict[str, subprocess.Popen] = {}

    def start(self, name: str, argv: Sequence[str | os.PathLike]) -> subprocess.Popen:
        """Start one process of the graph, stdout and stderr to `<log_dir>/<name>.log`."""
        log = open(self.log_dir / f'{name}.log', 'wb')  # noqa: SIM115 (closed with the process)
        process = subprocess.Popen(
            [str(a) for a in argv],
            env=self.env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        log.close()
        self.processes[name] = process
        return process

    def start_python(self, name: str, script: Path, *args: str) -> subprocess.Popen:
        """Start a Python script of the tests as a graph process."""
        return self.start(name, [sys.executable, script, *args])

    def log(self, name: str) -> str:
        """Return what a process printed so far (for assertion messages)."""
        return (self.log_dir / f'{name}.log').read_text(errors='replace')

    def stop(self) -> None:
        """SIGINT every process group, then SIGKILL what is still alive after a grace period."""
        for process in self.processes.values():
            _signal_group(process, signal.SIGINT)
        deadline = time.monotonic() + STOP_GRACE_S
        for process in self.processes.values():
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.wait(timeout=max(0.0, deadline - time.monotonic()))
            _signal_group(process, signal.SIGKILL)
            process.wait()
        if self._lease is not None:
            self._lease.release()


def _signal_group(process: subprocess.Popen, sig: signal.Signals) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, sig)
