"""The robot supervisor's status file (contract in docs/architecture.md), replaced atomically.

The process supervisor polls it from outside ROS; a reader must never see a half-written file,
so every write goes to a temporary file in the same directory, is fsynced, then renamed over
the old one (rename is atomic within a file system).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from foothold_supervisor.errors import StatusFileError


@dataclass(frozen=True)
class SupervisorStatus:
    """One snapshot of the campaign; the field names are the JSON keys of the contract."""

    wall_time: float  # unix time, s (the only wall-clock value the supervisor reports)
    sim_time_s: float
    runs_started: int
    runs_completed: int
    footholds_recorded: int
    current_run_id: str | None
    last_stop_reason: str | None

    @classmethod
    def from_dict(cls, data: dict) -> SupervisorStatus:
        """Build from a parsed status file; raise StatusFileError naming missing keys."""
        names = [f.name for f in dataclasses.fields(cls)]
        missing = [name for name in names if name not in data]
        if missing:
            raise StatusFileError(f'status file lacks keys {missing}; it is not a status file '
                                  'of this robot supervisor version.')
        return cls(**{name: data[name] for name in names})


def write_status_file(path: str | os.PathLike, status: SupervisorStatus) -> None:
    """Replace `path` with `status` as JSON: temp file, flush, fsync, rename."""
    target = Path(path)
    data = (json.dumps(dataclasses.asdict(status), allow_nan=False) + '\n').encode()
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f'.{target.name}.', suffix='.tmp',
                                        dir=target.parent)
    except OSError as err:
        raise StatusFileError(f'cannot create a status file in {target.parent} ({err}); '
                              'check the status_file parameter and permissions.') from err
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # mkstemp makes 0600; readers expect the usual mode
        with os.fdopen(fd, 'wb') as tmp:
            tmp.write(data)
            tmp.flush()
            os.fsync(tmp.fileno())
        os.replace(tmp_name, target)
    except OSError as err:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        raise StatusFileError(f'cannot write status file {target} ({err}); check free space '
                              'and permissions.') from err


def read_status_file(path: str | os.PathLike) -> SupervisorStatus:
    """Read and check a status file written by write_status_file."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as err:
        raise StatusFileError(f'cannot read status file {path} ({err})') from err
    if not isinstance(data, dict):
        raise StatusFileError(f'status file {path} must hold a JSON object')
    return SupervisorStatus.from_dict(data)
