"""The robot supervisor's status file, replaced atomically (schema in foothold_msgs_py).

The process supervisor polls it from outside ROS; a reader must never see a half-written file,
so every write goes through foothold_msgs_py.atomic_file (temporary, rename over; not
fsynced: the file is rewritten twice a second and read only while its graph runs).
"""

from __future__ import annotations

import os
from pathlib import Path

from foothold_msgs_py.status_schema import (
    StatusSchemaError,
    SupervisorStatus,
    read_status,
    write_status,
)
from foothold_supervisor.errors import StatusFileError


def write_status_file(path: str | os.PathLike, status: SupervisorStatus) -> None:
    """Replace `path` with `status` as JSON, atomically (foothold_msgs_py.atomic_file)."""
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        write_status(target, status)
    except OSError as err:
        raise StatusFileError(
            f'cannot write status file {target} ({err}); check the '
            'status_file parameter, free space and permissions.'
        ) from err


def read_status_file(path: str | os.PathLike) -> SupervisorStatus:
    """Read and check a status file written by write_status_file."""
    try:
        status = read_status(path)
    except (OSError, UnicodeDecodeError, StatusSchemaError) as err:
        raise StatusFileError(f'cannot read status file {path} ({err})') from err
    if status is None:
        raise StatusFileError(f'cannot read status file {path} (it does not exist)')
    return status
