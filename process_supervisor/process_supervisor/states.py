"""Worker states and the table of allowed transitions (supervisord-style)."""

from __future__ import annotations

from enum import StrEnum

from process_supervisor.errors import IllegalTransitionError


class WorkerState(StrEnum):
    """Life cycle of one worker, that is of one ROS graph and its successive restarts."""

    STOPPED = 'STOPPED'  # no graph; initial state and the state after a requested stop
    STARTING = 'STARTING'  # graph spawned, waiting for a status file with sim time > 0
    RUNNING = 'RUNNING'  # status file seen; watched for exits, hangs and its lifetime
    STOPPING = 'STOPPING'  # tearing the graph down: SIGINT -> SIGTERM -> SIGKILL
    BACKOFF = 'BACKOFF'  # graph gone after a failure; waiting before the next start
    FAILED = 'FAILED'  # too many fast consecutive failures; given up until started again


S = WorkerState

# (from, to) -> when it happens.
TRANSITIONS: dict[tuple[WorkerState, WorkerState], str] = {
    # STOPPED -> STARTING
    (S.STOPPED, S.STARTING): 'start requested: a terrain is chosen and the graph spawned',
    # STARTING -> RUNNING
    (S.STARTING, S.RUNNING): 'all processes alive and a fresh status file with sim time > 0',
    # STARTING -> STOPPING
    (S.STARTING, S.STOPPING): 'a process exited, no status file within the start grace '
    'period, a process is stuck, or stop requested',
    # RUNNING -> STOPPING
    (S.RUNNING, S.STOPPING): 'a process exited, the graph hung, its maximum lifetime '
    'passed, or stop requested',
    # STOPPING -> BACKOFF
    (S.STOPPING, S.BACKOFF): 'graph gone after a failure; the restart waits for the back-off',
    # STOPPING -> STARTING
    (S.STOPPING, S.STARTING): 'graph gone after a planned restart (maximum lifetime)',
    # STOPPING -> STOPPED
    (S.STOPPING, S.STOPPED): 'graph gone after a requested stop, or the restart policy '
    'says not to restart',
    # STOPPING -> FAILED
    (S.STOPPING, S.FAILED): 'graph gone and the limit of fast consecutive failures reached,'
    ' or gone after it stopped on a full disk (never restarted)',
    # BACKOFF -> STARTING
    (S.BACKOFF, S.STARTING): 'back-off delay over: a terrain is chosen and the graph spawned',
    # BACKOFF -> STOPPED
    (S.BACKOFF, S.STOPPED): 'stop requested while waiting to restart',
    # FAILED -> STARTING
    (S.FAILED, S.STARTING): 'an explicit start after the failure (operator retry)',
}

TERMINAL_STATES = frozenset({S.STOPPED, S.FAILED})


def check_transition(source: WorkerState, target: WorkerState) -> str:
    """Return why source -> target happens, or raise if the table does not allow it."""
    try:
        return TRANSITIONS[(source, target)]
    except KeyError:
        message = f'illegal worker transition {source.value} -> {target.value}'
        raise IllegalTransitionError(message) from None
