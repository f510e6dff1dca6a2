"""Exceptions of foothold_recorder, rooted in one base class so callers can catch them all."""

from __future__ import annotations


class FootholdRecorderError(Exception):
    """Base class of every error raised by foothold_recorder."""

    exit_code = 2  # CLI convention (docs/reliability.md): 2 bad input, 1 failed run


class RecordingFormatError(FootholdRecorderError, ValueError):
    """A recording file is truncated, corrupt or not in the documented schema."""


class RecordingExistsError(FootholdRecorderError, FileExistsError):
    """A writer refused to replace a recording that already exists."""


class RecorderStateError(FootholdRecorderError, RuntimeError):
    """A recorder or writer was used out of order (e.g. a sample after finish())."""

    exit_code = 1


class BagFormatError(FootholdRecorderError, ValueError):
    """An MCAP bag is truncated, unfinished or not a ROS 2 bag."""


class MessageDefinitionError(FootholdRecorderError, LookupError):
    """The .msg definition of a type (or of one it nests) could not be found."""


class OutputDirError(FootholdRecorderError, OSError):
    """The recordings folder cannot be created or written; the message says which."""


class RequestRefused(FootholdRecorderError):
    """A start/stop request that cannot be served now; the message says why."""


class RecorderBehind(RequestRefused):
    """A stop names a run end the recorder has not received yet; calling again will work."""


class DiskFullError(FootholdRecorderError, OSError):
    """The recordings folder's file system is full; the run in progress was discarded whole."""

    exit_code = 1


class RobotDescriptionError(FootholdRecorderError, ValueError):
    """A robot description (URDF) that cannot give the robot's link transforms."""


class ViewerError(FootholdRecorderError):
    """The viewer topics or the live view cannot be made as asked; the message says why."""
