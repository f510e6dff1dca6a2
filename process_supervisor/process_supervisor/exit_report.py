"""Why a node exited, for the console: the last line it logged and where its log is."""

from __future__ import annotations

from pathlib import Path

TAIL_BYTES = 4096  # the reason of an exit is in the last lines of a node's log
MAX_REASON_CHARS = 300


def last_log_line(log_path: Path) -> str | None:
    """The last non-empty line of a log file (shortened), or None if there is none."""
    try:
        with open(log_path, 'rb') as log:
            log.seek(0, 2)
            size = log.tell()
            log.seek(max(0, size - TAIL_BYTES))
            tail = log.read().decode('utf-8', errors='replace')
    except OSError:
        return None
    lines = [line.strip() for line in tail.splitlines() if line.strip()]
    if not lines:
        return None
    line = lines[-1]
    return line if len(line) <= MAX_REASON_CHARS else line[:MAX_REASON_CHARS] + '...'


def describe_exit(description: str, log_path: Path) -> str:
    """'robot_supervisor (pid 9) exited with code 1: <last log line> (log <path>)'."""
    line = last_log_line(log_path)
    said = f': {line}' if line else ''
    return f'{description}{said} (log {log_path})'
