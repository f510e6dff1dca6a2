"""The run state machine of the robot supervisor, and the campaign counters it keeps.

The node performs the service calls; this module only decides what comes next, so the
retry policy is plain Python with plain tests.
"""

from __future__ import annotations

from enum import StrEnum

from foothold_supervisor.errors import RunStateError, SupervisorConfigError

MAX_START_ATTEMPTS = 3  # ours: start_recording failures in a row before a fresh reset
MAX_STOP_ATTEMPTS = 3  # ours: stop_recording failures in a row before giving the run up


class RunState(StrEnum):
    """What the supervisor is doing; each state but IDLE and WALKING waits for one service."""

    IDLE = 'idle'  # nothing started yet
    RESETTING = 'resetting'  # reset_robot to a fresh rim point
    STARTING_RECORDING = 'starting_recording'  # start_recording, robot standing
    WALKING = 'walking'  # cmd_vel forward, deviations watched
    STOPPING = 'stopping'  # stop_recording with the deviation's reason
    DONE = 'done'  # every run of the graph's list is done; nothing more happens


class RunEvent(StrEnum):
    """Outcomes that move the machine."""

    BEGIN = 'begin'
    RESET_SUCCEEDED = 'reset_succeeded'
    RESET_FAILED = 'reset_failed'
    START_SUCCEEDED = 'start_succeeded'
    START_FAILED = 'start_failed'
    START_GAVE_UP = 'start_gave_up'
    DEVIATION = 'deviation'
    STOP_SUCCEEDED = 'stop_succeeded'
    STOP_FAILED = 'stop_failed'
    STOP_GAVE_UP = 'stop_gave_up'
    FINISH = 'finish'


TRANSITIONS: dict[tuple[RunState, RunEvent], RunState] = {
    # IDLE -> RESETTING: the campaign begins with a placement
    (RunState.IDLE, RunEvent.BEGIN): RunState.RESETTING,
    # RESETTING -> STARTING_RECORDING: the robot stands at its rim point
    (RunState.RESETTING, RunEvent.RESET_SUCCEEDED): RunState.STARTING_RECORDING,
    # RESETTING -> RESETTING: reset refused or timed out; try another rim point
    (RunState.RESETTING, RunEvent.RESET_FAILED): RunState.RESETTING,
    # STARTING_RECORDING -> WALKING: the recorder records; the robot is sent off
    (RunState.STARTING_RECORDING, RunEvent.START_SUCCEEDED): RunState.WALKING,
    # STARTING_RECORDING -> STARTING_RECORDING: start refused or timed out; ask again
    (RunState.STARTING_RECORDING, RunEvent.START_FAILED): RunState.STARTING_RECORDING,
    # STARTING_RECORDING -> RESETTING: too many start failures; begin afresh elsewhere
    (RunState.STARTING_RECORDING, RunEvent.START_GAVE_UP): RunState.RESETTING,
    # WALKING -> STOPPING: a major deviation ends the run
    (RunState.WALKING, RunEvent.DEVIATION): RunState.STOPPING,
    # STOPPING -> RESETTING: the recording is written; next run at another point
    (RunState.STOPPING, RunEvent.STOP_SUCCEEDED): RunState.RESETTING,
    # STOPPING -> STOPPING: stop refused or timed out; ask again
    (RunState.STOPPING, RunEvent.STOP_FAILED): RunState.STOPPING,
    # STOPPING -> RESETTING: the recorder does not stop the run; leave it and go on
    (RunState.STOPPING, RunEvent.STOP_GAVE_UP): RunState.RESETTING,
    # RESETTING -> DONE: the list of runs given to this graph is used up
    (RunState.RESETTING, RunEvent.FINISH): RunState.DONE,
}


class RunStateMachine:
    """The state, the retry counts and the counters the status file reports."""

    def __init__(
        self,
        max_start_attempts: int = MAX_START_ATTEMPTS,
        max_stop_attempts: int = MAX_STOP_ATTEMPTS,
    ) -> None:
        """Start IDLE with zero counters."""
        if max_start_attempts < 1 or max_stop_attempts < 1:
            raise SupervisorConfigError(
                f'max_start_attempts={max_start_attempts} and max_stop_attempts='
                f'{max_stop_attempts} must both be >= 1.'
            )
        self.max_start_attempts = max_start_attempts
        self.max_stop_attempts = max_stop_attempts
        self.state = RunState.IDLE
        self.runs_started = 0
        self.runs_completed = 0
        self.footholds_recorded = 0
        self.current_run_id: str | None = None
        self.last_stop_reason: str | None = None
        self.stop_reason: str | None = None  # reason of the run being stopped
        self._start_failures = 0
        self._stop_failures = 0

    def _fire(self, event: RunEvent) -> RunState:
        """Apply one transition of the table, or raise RunStateError (a bug in the caller)."""
        try:
            self.state = TRANSITIONS[(self.state, event)]
        except KeyError as err:
            raise RunStateError(f'event {event} is not allowed in state {self.state}') from err
        return self.state

    def begin(self) -> RunState:
        """Start the campaign."""
        return self._fire(RunEvent.BEGIN)

    def reset_succeeded(self) -> RunState:
        """The robot stands at its new start point."""
        self._start_failures = 0
        return self._fire(RunEvent.RESET_SUCCEEDED)

    def reset_failed(self) -> RunState:
        """The reset was refused or timed out; the next attempt uses a new point."""
        return self._fire(RunEvent.RESET_FAILED)

    def start_succeeded(self, recording_id: str) -> RunState:
        """The recorder started run `recording_id`."""
        self._fire(RunEvent.START_SUCCEEDED)
        self.runs_started += 1
        self.current_run_id = recording_id
        return self.state

    def start_failed(self) -> RunState:
        """start_recording failed: retry, or reset afresh after too many failures."""
        self._start_failures += 1
        if self._start_failures >= self.max_start_attempts:
            return self._fire(RunEvent.START_GAVE_UP)
        return self._fire(RunEvent.START_FAILED)

    def deviation(self, reason: str) -> RunState:
        """A deviation ends the walking run with `reason`."""
        self._fire(RunEvent.DEVIATION)
        self._stop_failures = 0
        self.stop_reason = reason
        self.last_stop_reason = reason
        return self.state

    def stop_succeeded(self, footholds_recorded: int) -> RunState:
        """The recorder wrote the run with `footholds_recorded` footholds."""
        self._fire(RunEvent.STOP_SUCCEEDED)
        self.runs_completed += 1
        self.footholds_recorded += footholds_recorded
        self.current_run_id = None
        self.stop_reason = None
        return self.state

    def finish(self) -> RunState:
        """No run is left to do."""
        return self._fire(RunEvent.FINISH)

    def stop_failed(self) -> RunState:
        """stop_recording failed: retry, or give the run up after too many failures."""
        self._stop_failures += 1
        if self._stop_failures >= self.max_stop_attempts:
            self.current_run_id = None
            self.stop_reason = None
            return self._fire(RunEvent.STOP_GAVE_UP)
        return self._fire(RunEvent.STOP_FAILED)
