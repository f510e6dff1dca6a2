"""Checks of bag_player's input before anything is published: one clear line, no traceback."""

from __future__ import annotations

import math
import os
from pathlib import Path

from foothold_recorder.bag import bag_topics
from foothold_recorder.errors import BagFormatError

MCAP_MAGIC = b'\x89MCAP0\r\n'
MAX_RATE = 1000.0  # bag_player's parameter range


def check_rate(rate: object) -> float:
    """A playback rate in [0, MAX_RATE]; ValueError naming the value."""
    if (
        isinstance(rate, bool)
        or not isinstance(rate, int | float)
        or not (math.isfinite(rate) and 0.0 <= rate <= MAX_RATE)
    ):
        raise ValueError(
            f'rate:={rate} is not a number in [0, {MAX_RATE:g}]; pass 1.0 for the '
            'original timing or 0 for as fast as the subscribers allow'
        )
    return float(rate)


def playable_topics(path: str | os.PathLike[str]) -> dict[str, str]:
    """{topic: type name} of a whole, finished bag; BagFormatError saying what is wrong."""
    path = Path(path)
    if not path.exists():
        raise BagFormatError(f'bag {path} does not exist; pass -p bag:=<run>.mcap')
    if not path.is_file():
        raise BagFormatError(f'bag {path} is not a file; pass -p bag:=<run>.mcap')
    try:
        with open(path, 'rb') as stream:
            magic = stream.read(len(MCAP_MAGIC))
    except OSError as err:
        raise BagFormatError(f'bag {path} cannot be read ({err.strerror})') from err
    if not magic:
        raise BagFormatError(f'bag {path} is empty; it is not a recording')
    if magic != MCAP_MAGIC:
        raise BagFormatError(f'bag {path} is not an MCAP file; pass a recorder run_*.mcap')
    try:
        topics = bag_topics(path)
    except BagFormatError:
        raise
    except Exception as err:  # noqa: BLE001 - the mcap reader raises many types on bad bytes
        raise BagFormatError(
            f'bag {path} is truncated or corrupt ({type(err).__name__}); '
            'its run cannot be replayed'
        ) from err
    if not topics:
        raise BagFormatError(f'bag {path} has no topics; nothing to replay')
    return topics
