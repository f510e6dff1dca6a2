"""Exceptions of foothold_sim: one base class, each message says what is wrong and what to do."""

from __future__ import annotations


class FootholdSimError(Exception):
    """Base class of every error raised on purpose by foothold_sim."""

    exit_code = 2  # CLI convention (docs/reliability.md): 2 bad input, 1 failed run


class TerrainFormatError(FootholdSimError):
    """A terrain file pair (.png + .json) is missing, malformed or inconsistent."""


class TerrainExistsError(FootholdSimError):
    """Saving a terrain would overwrite an existing file; the writer refuses."""


class TerrainConfigError(FootholdSimError):
    """A terrain configuration has values that cannot produce a valid terrain."""


class SimulationError(FootholdSimError):
    """The physics simulation cannot continue (bad placement, lost ground, exploded state)."""

    exit_code = 1


class GaitError(FootholdSimError):
    """The gait controller was given an impossible command or configuration."""
