"""The robot supervisor's status file: one schema for its writer and its readers (no ROS).

The robot supervisor node replaces the file atomically at least once per wall second; the
process supervisor (liveness) and the stand-in graph read or imitate it. Field names are the
JSON keys of the contract (docs/architecture.md).
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from foothold_msgs_py.atomic_file import write_json

_FLOAT_FIELDS = ('wall_time', 'sim_time_s')
_INT_FIELDS = ('runs_started', 'runs_completed', 'footholds_recorded')
_OPTIONAL_STR_FIELDS = ('current_run_id', 'last_stop_reason')


class StatusSchemaError(ValueError):
    """A status file that is not valid JSON of this schema."""


@dataclass(frozen=True)
class SupervisorStatus:
    """One snapshot of the campaign as the robot supervisor reports it."""

    wall_time: float  # unix time, s (the only wall-clock value the supervisor reports)
    sim_time_s: float
    runs_started: int
    runs_completed: int
    footholds_recorded: int
    current_run_id: str | None
    last_stop_reason: str | None

    def to_json(self) -> dict[str, Any]:
        """The JSON object written to the file."""
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, data: Any) -> SupervisorStatus:
        """Validate a parsed status file; StatusSchemaError names what is wrong."""
        if not isinstance(data, Mapping):
            raise StatusSchemaError('the status file is not a JSON object')
        missing = [name for name in (*_FLOAT_FIELDS, *_INT_FIELDS) if name not in data]
        if missing:
            raise StatusSchemaError(
                f'the status file lacks keys {missing}; it is not a status '
                'file of this robot supervisor version.'
            )
        try:
            values = {name: float(data[name]) for name in _FLOAT_FIELDS}
            values.update({name: int(data[name]) for name in _INT_FIELDS})
        except (TypeError, ValueError) as err:
            raise StatusSchemaError(
                f'the status file has a field of the wrong type: {err}'
            ) from err
        optional = {name: data.get(name) for name in _OPTIONAL_STR_FIELDS}  # null or absent
        values.update({name: None if v is None else str(v) for name, v in optional.items()})
        return cls(**values)


def write_status(path: str | os.PathLike[str], status: SupervisorStatus) -> None:
    """Replace `path` with `status` atomically (NaN is refused: ValueError).

    Not fsynced: it is rewritten twice a second and read only while its graph runs.
    """
    write_json(path, status.to_json(), replace=True, durable=False, allow_nan=False)


def read_status(path: str | os.PathLike[str]) -> SupervisorStatus | None:
    """Read and validate a status file; None if it does not exist yet."""
    try:
        text = Path(path).read_text(encoding='utf-8')
    except FileNotFoundError:
        return None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise StatusSchemaError(f'the status file is not JSON ({err})') from err
    return SupervisorStatus.from_json(data)
