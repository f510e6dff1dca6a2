"""Decide from outside ROS whether a graph makes progress: status file, recordings, psutil.

The robot supervisor node replaces its status file atomically at least once per wall second
(schema: foothold_msgs_py.status_schema, shared with the writer). The recorder writes
`<run_id>.json.gz` / `.mcap` under their final names only when complete.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Mapping
from pathlib import Path

import psutil

from foothold_msgs_py.run_files import HIDDEN_PREFIX, is_recording
from foothold_msgs_py.status_schema import SupervisorStatus, read_status
from process_supervisor.config import WorkerConfig

# A status whose wall_time is older than the spawn by more than this is left over from an
# earlier graph (a builder that reuses the path) and does not make the graph ready.
STATUS_CLOCK_SLACK_S = 5.0
STUCK_STATUSES = frozenset({psutil.STATUS_STOPPED, psutil.STATUS_TRACING_STOP})


def count_recordings(recordings_dir: Path) -> int:
    """Number of finished recordings (`<run_id>.json.gz` under its final name)."""
    try:
        with os.scandir(recordings_dir) as entries:
            return sum(1 for e in entries if is_recording(e.name))
    except FileNotFoundError:
        return 0


def hidden_bytes(recordings_dir: Path) -> int:
    """Bytes of the hidden files (runs being written) directly in the recordings folder."""
    total = 0
    try:
        with os.scandir(recordings_dir) as entries:
            for entry in entries:
                if entry.name.startswith(HIDDEN_PREFIX):
                    with contextlib.suppress(FileNotFoundError):
                        total += entry.stat(follow_symlinks=False).st_size
    except FileNotFoundError:
        return 0
    return total


def stuck_processes(pids: Mapping[str, int]) -> dict[str, str]:
    """Processes in state stopped (T) or traced, by name -> psutil status."""
    stuck = {}
    for name, pid in pids.items():
        try:
            status = psutil.Process(pid).status()
        except psutil.Error:
            continue
        if status in STUCK_STATUSES:
            stuck[name] = status
    return stuck


class LivenessMonitor:
    """Tracks one graph's progress; tick-driven with an injected monotonic `now`."""

    def __init__(
        self,
        status_file: Path,
        recordings_dir: Path,
        config: WorkerConfig,
        *,
        spawned_wall: float,
        now: float,
    ) -> None:
        """Start watching; clocks count from now (the spawn)."""
        self.status_file = status_file
        self.recordings_dir = recordings_dir
        self.config = config
        self.spawned_wall = spawned_wall
        self.status: SupervisorStatus | None = None
        self.read_errors = 0
        self.last_error: str | None = None
        self._file_id: tuple[int, int, int] | None = None
        self._last_status_change = now
        self._last_sim_progress = now
        self._last_foothold_progress = now
        self._best_sim_time_s = float('-inf')
        self._best_footholds = -1
        self._recordings_dir_mtime: int | None = None
        self._recordings_at_start = count_recordings(recordings_dir)
        self.recordings = self._recordings_at_start
        self.partial_bytes = 0  # size of the run in progress (its hidden files), last poll

    @property
    def ready(self) -> bool:
        """True once a fresh, valid status file shows the simulation running (sim time > 0).

        The robot supervisor writes its first status before the simulator has built its
        terrain (20 s and more for a full heightfield); that wait belongs to the start grace
        period, not to the hang timeout of a running graph.
        """
        return self.status is not None and self.status.sim_time_s > 0

    @property
    def new_recordings(self) -> int:
        """Finished recordings that appeared since this graph started."""
        return self.recordings - self._recordings_at_start

    def arm(self, now: float) -> None:
        """Enter RUNNING: the hang clocks start now."""
        self._last_status_change = self._last_sim_progress = now
        self._last_foothold_progress = now

    def poll(self, now: float) -> None:
        """Re-read the status file if it changed, rescan recordings if the folder changed."""
        self._poll_status(now)
        self._poll_recordings(now)
        self.partial_bytes = hidden_bytes(self.recordings_dir)

    def _poll_status(self, now: float) -> None:
        """Read a replaced status file and note sim-time and foothold progress."""
        try:
            info = os.stat(self.status_file)
        except FileNotFoundError:
            return
        file_id = (info.st_ino, info.st_mtime_ns, info.st_size)
        if file_id == self._file_id:
            return
        self._file_id = file_id
        try:
            status = read_status(self.status_file)
        except (OSError, TypeError, ValueError) as err:
            self.read_errors += 1
            self.last_error = f'{self.status_file}: {err}'
            return
        if status is None or status.wall_time < self.spawned_wall - STATUS_CLOCK_SLACK_S:
            return
        self.status = status
        self._last_status_change = now
        if status.sim_time_s > self._best_sim_time_s:
            self._best_sim_time_s = status.sim_time_s
            self._last_sim_progress = now
        if status.footholds_recorded > self._best_footholds:
            self._best_footholds = status.footholds_recorded
            self._last_foothold_progress = now

    def _poll_recordings(self, now: float) -> None:
        """A new finished recording counts as foothold progress."""
        try:
            mtime = os.stat(self.recordings_dir).st_mtime_ns
        except FileNotFoundError:
            return
        if mtime == self._recordings_dir_mtime:
            return
        self._recordings_dir_mtime = mtime
        count = count_recordings(self.recordings_dir)
        if count > self.recordings:
            self._last_foothold_progress = now
        self.recordings = count

    def hang_reason(self, now: float) -> str | None:
        """Why the graph counts as hung, or None while it makes progress."""
        timeout_s = self.config.hang_timeout_s
        if now - self._last_status_change >= timeout_s:
            quiet_s = now - self._last_status_change
            return (
                f'status file {self.status_file} not updated for {quiet_s:.1f} s'
                f' (hang timeout {timeout_s:g} s)'
            )
        if now - self._last_sim_progress >= timeout_s:
            sim = self.status.sim_time_s if self.status else float('nan')
            return (
                f'sim_time_s stuck at {sim:.3f} s for {now - self._last_sim_progress:.1f} s'
                f' (hang timeout {timeout_s:g} s)'
            )
        stall_s = self.config.foothold_stall_timeout_s
        if stall_s is not None and now - self._last_foothold_progress >= stall_s:
            return (
                f'no new foothold or recording for {now - self._last_foothold_progress:.1f} s'
                f' (foothold stall timeout {stall_s:g} s)'
            )
        return None
