"""Checks every node callback runs on its input before any library call.

A bad request is answered (`success: false` and a reason) and a bad topic message is dropped
and counted; nothing a publisher or client sends may end a node. Shared by the simulator and
the recorder so both sides name the same causes.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

# File-name safe identifiers: terrain ids and run labels become parts of file names.
IDENTIFIER_RE = re.compile(r'[A-Za-z0-9_-]+')
MAX_IDENTIFIER_CHARS = 64  # run_<stamp>_<terrain_id>_<n>.json stays far below NAME_MAX 255
MAX_REASON_CHARS = 1024  # a stop reason is stored in the run's metadata


def non_finite(**values: float) -> str | None:
    """'linear.x=nan' for the first value that is NaN or infinite, else None."""
    for name, value in values.items():
        if not math.isfinite(value):
            return f'{name}={value}'
    return None


def identifier_problem(name: str, value: str, *, allow_empty: bool = False) -> str | None:
    """Why `value` cannot be the identifier `name` (None if it can): what to pass instead."""
    if not value:
        return None if allow_empty else f'{name} is empty; pass e.g. terrain_000'
    if len(value) > MAX_IDENTIFIER_CHARS:
        return (
            f'{name} has {len(value)} characters; at most {MAX_IDENTIFIER_CHARS} '
            '(it becomes part of a file name)'
        )
    if not IDENTIFIER_RE.fullmatch(value):
        return (
            f'{name} {value[:MAX_IDENTIFIER_CHARS]!r} has characters other than '
            'A-Z a-z 0-9 _ - (it becomes part of a file name)'
        )
    return None


def reason_problem(value: str) -> str | None:
    """Why a stop reason cannot be stored (None if it can)."""
    if len(value) > MAX_REASON_CHARS:
        return f'reason has {len(value)} characters; at most {MAX_REASON_CHARS}'
    if any(not ch.isprintable() for ch in value):
        return 'reason has control characters; pass printable text'
    return None


class RejectionLog:
    """Counts rejected inputs by cause; logs the first of each cause only (no log floods)."""

    def __init__(self, log: Callable[[str], None]) -> None:
        self._log = log
        self.counts: dict[str, int] = {}

    def reject(self, cause: str, detail: str) -> None:
        """Count one rejection of `cause`; log it if it is the first of its cause."""
        self.counts[cause] = self.counts.get(cause, 0) + 1
        if self.counts[cause] == 1:
            self._log(f'rejected {cause}: {detail} (further ones are counted, not logged)')


def start_only_problem(parameters, start_only: frozenset[str], node_name: str) -> str | None:
    """Why a run-time parameter change is refused (None if it is not): the node reads these
    parameters at start only, so accepting the change would ignore it silently."""
    for parameter in parameters:
        if parameter.name in start_only:
            return f'{parameter.name} is read at start only; restart the {node_name} to change it'
    return None


def start_up_parameter_errors() -> tuple[type[Exception], ...]:
    """rclpy's errors for a bad `-p name:=value` at start (caught in each node's main)."""
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    return InvalidParameterTypeException, InvalidParameterValueException


def bad_start_parameter(node_name: str, err: Exception) -> SystemExit:
    """SystemExit with one line naming the bad start-up parameter and what to do."""
    return SystemExit(
        f'{node_name}: {err}; fix the -p value (see the parameter table in README.md)'
    )
