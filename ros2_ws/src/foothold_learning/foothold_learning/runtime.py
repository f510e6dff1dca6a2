"""Process settings for torch on a shared 2-core machine; must run before torch is imported."""

from __future__ import annotations

import os
import warnings

# Measured on the 2-core project machine under load from other jobs: with OpenMP's default
# spinning wait, 2 torch threads trained the CNN 4x slower than 1 thread (and a single-patch
# forward took 26 ms instead of 0.9 ms); with passive waiting, 2 threads are 2x faster than 1.
THREAD_ENV = {'OMP_WAIT_POLICY': 'PASSIVE'}


def prepare_environment() -> None:
    """Set the OpenMP environment defaults (a user's own settings win)."""
    for name, value in THREAD_ENV.items():
        os.environ.setdefault(name, value)


def warn_if_spinning(threads: int) -> None:
    """Warn once if torch runs several threads with OpenMP's default spinning wait."""
    if threads > 1 and os.environ.get('OMP_WAIT_POLICY', '').upper() != 'PASSIVE':
        warnings.warn(
            'OMP_WAIT_POLICY is not PASSIVE: on a shared machine several torch '
            'threads can be much slower than one; set it before importing torch '
            '(foothold_learning.runtime.prepare_environment)',
            RuntimeWarning,
            stacklevel=3,
        )
