"""Exceptions of the process supervisor, rooted in one base class."""

from __future__ import annotations


class ProcessSupervisorError(Exception):
    """Base class of every error the process supervisor raises on purpose."""

    exit_code = 2  # CLI convention (docs/reliability.md): 2 bad input, 1 failed run


class ConfigError(ProcessSupervisorError):
    """A knob has a value the supervisor cannot work with."""


class InputError(ProcessSupervisorError):
    """Bad input found before anything starts (terrains, output folder, install)."""


class CampaignLockedError(ProcessSupervisorError):
    """Another supervisor already works in this campaign folder."""


class SpawnError(ProcessSupervisorError):
    """A graph process could not be started."""

    exit_code = 1


class IllegalTransitionError(ProcessSupervisorError):
    """A state change that the transition table does not allow (a bug in the supervisor)."""

    exit_code = 1
