"""argparse types for the learning commands' numeric flags: a value out of range is a usage
error (one line, exit 2, docs/reliability.md) before anything runs, not a library traceback.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path

MAX_THREADS = 256  # torch cannot start 100,000 threads; no machine here has this many cores


def whole_number(low: int, high: int | None = None) -> Callable[[str], int]:
    """Type: an integer in [low, high] (no upper bound when high is None)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not an integer') from None
        if value < low or (high is not None and value > high):
            upper = f', at most {high}' if high is not None else ''
            raise argparse.ArgumentTypeError(
                f'{value} is out of range; pass at least {low}{upper}'
            )
        return value

    parse.__name__ = 'integer'
    return parse


def real_number(
    low: float, high: float = math.inf, *, low_open: bool = False, high_open: bool = False
) -> Callable[[str], float]:
    """Type: a finite float in the interval low..high (each end open or closed)."""
    interval = f'{"(" if low_open else "["}{low:g}, {high:g}{")" if high_open else "]"}'

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
        inside = (value > low if low_open else value >= low) and (
            value < high if high_open else value <= high
        )
        if not (math.isfinite(value) and inside):
            raise argparse.ArgumentTypeError(f'{value:g} is outside {interval}')
        return value

    parse.__name__ = 'number'
    return parse


THREADS = whole_number(1, MAX_THREADS)
AT_LEAST_ONE = whole_number(1)
NON_NEGATIVE_INT = whole_number(0)
POSITIVE = real_number(0.0, low_open=True)
NON_NEGATIVE = real_number(0.0)
SHARE = real_number(0.0, 1.0, high_open=True)  # a share of the runs that leaves some over
POSITIVE_SHARE = real_number(0.0, 1.0, low_open=True, high_open=True)
POSITIVE_SHARE_OR_ALL = real_number(0.0, 1.0, low_open=True)  # 1: the whole training set


def models_folder(text: str) -> str:
    """Type of --models: a `foothold train` folder as given, or `reference[:set]`, the
    shipped reference models (models/reference.py), checked against their manifest."""
    from foothold_learning.errors import ModelFileError
    from foothold_learning.models.reference import resolve_models

    try:
        return resolve_models(text)
    except ModelFileError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def models_path(text: str) -> Path:
    """models_folder as a Path."""
    return Path(models_folder(text))


models_folder.__name__ = models_path.__name__ = 'models folder'
