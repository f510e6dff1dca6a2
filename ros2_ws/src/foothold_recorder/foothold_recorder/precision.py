"""The precision a recording keeps: sim-time stamps float64, physics values float32.

Why float32: its 24-bit mantissa resolves 1 um on the +-10 m of a 2049 px terrain and 1e-7 of
a force, far below what PyBullet's contacts or the dataset (float32 columns, 1 cm terrain
pixels) resolve, while a float64 physics value carries 29 more bits of solver noise that no
compressor can shrink: at float32 a run's JSON is half as big (docs/recording_format.md).
Stamps stay float64: a float32 second is 61 us at 1000 s, too coarse for 100 Hz states.
"""

from __future__ import annotations

import numpy as np

# What RunRecorder rounds every physics column to (recording format 4).
STORED_DTYPE = np.float32


def rounded(values: np.ndarray, dtype: type = STORED_DTYPE) -> np.ndarray:
    """A float64 array of `values` rounded to `dtype` (float64: unchanged); a finite value
    beyond `dtype`'s range stays as it is (it would become inf), and the writer then stores
    its array as float64."""
    values = np.asarray(values, dtype=np.float64)
    if dtype is np.float64:
        return values
    with np.errstate(over='ignore'):
        out = values.astype(dtype).astype(np.float64)
    overflow = np.isinf(out) & np.isfinite(values)
    out[overflow] = values[overflow]
    return out


def compact(values: np.ndarray) -> np.ndarray:
    """`values` as float32 when that loses nothing (NaN included), else as float64.

    The writer stores an array in the narrowest type that holds it exactly, so writing never
    loses a digit: a recording rounded by the recorder is stored as float32, any other one
    (a hand-made or older recording) keeps float64.
    """
    values = np.asarray(values, dtype=np.float64)
    with np.errstate(over='ignore'):  # beyond float32's range: not exact, kept float64
        narrow = values.astype(np.float32)
    with np.errstate(invalid='ignore'):
        exact = np.array_equal(narrow.astype(np.float64), values, equal_nan=True)
    return narrow if exact else values
