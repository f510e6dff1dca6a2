"""Exceptions of the learning tools, rooted in one base class so callers can catch them all."""

from __future__ import annotations


class FootholdLearningError(Exception):
    """Base class: every error the learning tools raise on purpose derives from it."""

    exit_code = 2  # CLI convention (docs/reliability.md): 2 bad input, 1 failed run


class DatasetError(FootholdLearningError):
    """The dataset file is missing, unreadable or does not follow the dataset contract."""


class SplitError(FootholdLearningError):
    """The requested split cannot be made (unknown terrain, too few runs, empty set)."""


class ModelFileError(FootholdLearningError):
    """A model directory or file is missing, incomplete or inconsistent with another one."""


class TerrainInputError(FootholdLearningError):
    """A terrain given for scoring cannot be loaded or is too small to score."""


class OutputExistsError(FootholdLearningError):
    """An output file exists already; writers refuse to overwrite without being told to."""


class BackendError(FootholdLearningError):
    """The chosen compute backend (Ray) cannot be reached or started."""
