"""Start real node processes as one graph on their own ROS domain, and tear them down."""

from __future__ import annotations

import contextlib
import itertools
import os
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from process_supervisor.ros_environment import ros_environment

# Domains 0..232 are valid for Fast DDS; start from an offset per pytest process so that
# two test sessions on one machine (a developer and CI) rarely share a domain.
_DOMAIN_FIRST, _DOMAIN_COUNT = 100, 100
_domains = itertools.count((os.getpid() * 7) % _DOMAIN_COUNT)
STOP_GRACE_S = 5.0


def next_domain_id() -> int:
    """Return a ROS_DOMAIN_ID that no other graph of this test session uses."""
    return _DOMAIN_FIRST + next(_domains) % _DOMAIN_COUNT


class RosGraph:
    """Processes of one graph; each in its own process group, logs under `log_dir`."""

    def __init__(self, log_dir: Path, domain_id: int | None = None) -> None:
        self.log_dir = log_dir
        self.domain_id = next_domain_id() if domain_id is None else domain_id
        self.env = ros_environment(self.domain_id)
        self.processes: dict[str, subprocess.Popen] = {}

    def start(self, name: str, argv: Sequence[str | os.PathLike]) -> subprocess.Popen:
        """Start one process of the graph, stdout and stderr to `<log_dir>/<name>.log`."""
        log = open(self.log_dir / f'{name}.log', 'wb')  # noqa: SIM115 (closed with the process)
        process = subprocess.Popen([str(a) for a in argv], env=self.env, stdout=log,
                                   stderr=subprocess.STDOUT, start_new_session=True)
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


def _signal_group(process: subprocess.Popen, sig: signal.Signals) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, sig)
