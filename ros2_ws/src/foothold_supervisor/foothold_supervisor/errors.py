"""Exceptions of foothold_supervisor: one base class; each message says what to do."""

from __future__ import annotations


class SupervisorError(Exception):
    """Base class of every error raised on purpose by foothold_supervisor."""


class SupervisorConfigError(SupervisorError):
    """A parameter or the terrain file makes the campaign impossible to run."""


class StatusFileError(SupervisorError):
    """The status file cannot be written or read."""


class RunStateError(SupervisorError):
    """An event arrived that the run state machine does not allow in its current state."""
