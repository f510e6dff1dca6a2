"""The four filters of thesis 2.2.1, each on a hand-made run; flags never delete rows."""

from __future__ import annotations

import numpy as np

from foothold_learning.dataset.build_config import FILTER_BITS, FILTER_NAMES, DatasetConfig
from foothold_learning.dataset.features import run_rows
from foothold_learning.dataset.filters import after_slip_mask, flag_counts
from foothold_sim.terrain import Terrain
from foothold_testing.synthetic_recordings import STANCE_SAMPLES, synthetic_recording

FIRST_LAST, SHORT_RUN, AFTER_SLIP, SHORT_TOUCHDOWN = (FILTER_BITS[n] for n in FILTER_NAMES)
DATE = '2024-05-01T12:00:00.000+00:00'
DEFAULT = DatasetConfig()


def _flags(n, slips=None, stance_samples=None, config=DEFAULT) -> np.ndarray:
    slip = np.zeros(n) if slips is None else np.asarray(slips, dtype=float)
    recording = synthetic_recording(
        'flat',
        'r',
        DATE,
        n,
        np.random.default_rng(1),
        slip_m=slip,
        slip_direction_body_rad=np.zeros(n),
        stance_samples=stance_samples,
        roll_noise_m=0.0,
    )
    columns, _ = run_rows(recording, Terrain.flat(401), config, 'r')
    assert columns['filter_flags'].shape == (n,)
    return columns['filter_flags']


def test_bits_follow_the_contract_order() -> None:
    assert FILTER_NAMES == ('first_last', 'short_run', 'after_slip', 'short_touchdown')
    assert (FIRST_LAST, SHORT_RUN, AFTER_SLIP, SHORT_TOUCHDOWN) == (1, 2, 4, 8)


def test_first_and_last_four_footholds() -> None:
    flags = _flags(12)
    np.testing.assert_array_equal(flags, [FIRST_LAST] * 4 + [0] * 4 + [FIRST_LAST] * 4)


def test_short_run_flags_every_foothold_of_runs_under_ten() -> None:
    assert np.all(_flags(9) & SHORT_RUN)
    assert not np.any(_flags(10) & SHORT_RUN)
    assert np.all(_flags(3) == FIRST_LAST | SHORT_RUN)


def test_four_footholds_after_a_slip_above_the_threshold() -> None:
    slips = np.zeros(20)
    slips[8] = 0.03  # above 2 cm: flags 9..12
    slips[15] = 0.019  # below the threshold: not a slip
    flags = _flags(20, slips)
    after = np.flatnonzero(flags & AFTER_SLIP)
    np.testing.assert_array_equal(after, [9, 10, 11, 12])
    assert flags[8] == 0  # the slipping foothold itself is the label, not filtered


def test_slip_threshold_is_a_parameter() -> None:
    slips = np.zeros(20)
    slips[8] = 0.015
    assert not np.any(_flags(20, slips) & AFTER_SLIP)
    config = DatasetConfig(slip_threshold_m=0.01, after_slip_footholds=2)
    np.testing.assert_array_equal(
        np.flatnonzero(_flags(20, slips, config=config) & AFTER_SLIP), [9, 10]
    )


def test_short_touchdowns() -> None:
    samples = np.full(20, STANCE_SAMPLES)
    samples[[6, 7, 8, 9]] = [1, 3, 4, 2]  # at 50 Hz: 0 s, 0.04 s, 0.06 s, 0.02 s
    flags = _flags(20, stance_samples=samples)
    np.testing.assert_array_equal(np.flatnonzero(flags & SHORT_TOUCHDOWN), [6, 7, 9])


def test_after_slip_mask_windows_and_counts() -> None:
    slipped = np.zeros(10, dtype=bool)
    slipped[[0, 7]] = True
    np.testing.assert_array_equal(np.flatnonzero(after_slip_mask(slipped, 4)), [1, 2, 3, 4, 8, 9])
    flags = np.array([0, 1, 3, 8, 12], dtype=np.uint8)
    assert flag_counts(flags) == {
        'first_last': 2,
        'short_run': 1,
        'after_slip': 1,
        'short_touchdown': 2,
    }
