"""The thesis's foothold filters (2.2.1) as bit flags; nothing is deleted, only flagged."""

from __future__ import annotations

import numpy as np

from foothold_learning.dataset.build_config import FILTER_BITS, DatasetConfig


def after_slip_mask(slipped: np.ndarray, count: int) -> np.ndarray:
    """Rows that follow, within `count` rows, a row where `slipped` is true."""
    n = slipped.shape[0]
    cumulative = np.concatenate([[0], np.cumsum(slipped, dtype=np.int64)])
    j = np.arange(n)
    window = cumulative[j] - cumulative[np.maximum(j - count, 0)]  # slips in rows j-count..j-1
    return window > 0


def run_filter_flags(
    slip_m: np.ndarray,
    stance_duration_s: np.ndarray,
    n_samples: np.ndarray,
    finite: np.ndarray,
    config: DatasetConfig,
) -> np.ndarray:
    """Filter flags (N,) uint8 of one run's footholds, given in foothold index order."""
    n = slip_m.shape[0]
    flags = np.zeros(n, dtype=np.uint8)
    position = np.arange(n)
    edge = (position < config.edge_footholds) | (position >= n - config.edge_footholds)
    flags[edge] |= FILTER_BITS['first_last']
    if n < config.min_run_footholds:
        flags |= FILTER_BITS['short_run']
    slipped = np.nan_to_num(slip_m, nan=0.0) > config.slip_threshold_m
    flags[after_slip_mask(slipped, config.after_slip_footholds)] |= FILTER_BITS['after_slip']
    short = (
        (stance_duration_s < config.min_stance_duration_s)
        | (n_samples < config.min_stance_samples)
        | ~finite
    )
    flags[short] |= FILTER_BITS['short_touchdown']
    return flags


def flag_counts(flags: np.ndarray) -> dict[str, int]:
    """How many rows each filter flags (a row may be flagged by several)."""
    return {name: int(np.count_nonzero(flags & bit)) for name, bit in FILTER_BITS.items()}
