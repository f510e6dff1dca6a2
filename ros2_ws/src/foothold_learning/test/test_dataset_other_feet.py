"""The other feet at touchdown (other_feet_position_m): last known sample, id order, NaN."""

from __future__ import annotations

import numpy as np
import pytest

from foothold_learning.dataset.build_config import DatasetConfig
from foothold_learning.dataset.features import other_feet_at, run_rows
from foothold_recorder.recording import Foothold
from foothold_testing.synthetic_datasets import synthetic_terrain
from foothold_testing.synthetic_recordings import FOOT_RADIUS_M, synthetic_recording


def _foothold(index: int, foot: str, times: list[float], x: float, centre: bool = True):
    """A stance of len(times) samples at x, contact at z 0, ball centre 2.5 cm above."""
    k = len(times)
    contact = np.column_stack([np.full(k, x), np.arange(k) * 0.001, np.zeros(k)])
    return Foothold(
        index=index,
        foot_id=foot,
        timestamps=np.asarray(times, dtype=np.float64),
        foot_position=contact,
        foot_orientation=np.tile([0.0, 0.0, 0.0, 1.0], (k, 1)),
        force_profile=np.tile([0.0, 0.0, 75.0], (k, 1)),
        torque_profile=np.zeros((k, 3)),
        foot_centre=contact + (0.0, 0.0, FOOT_RADIUS_M) if centre else None,
    )


def test_the_sample_at_or_before_touchdown_in_foot_id_order():
    footholds = [
        _foothold(0, 'RF', [0.0, 0.1, 0.2], 1.0),
        _foothold(1, 'LH', [0.15, 0.25], 2.0, centre=False),  # contact point: no ball centre
        _foothold(2, 'LF', [0.2, 0.3], 3.0),
        _foothold(3, 'RF', [0.5, 0.6], 4.0),  # RF again, after LF's touchdown
    ]
    others = other_feet_at(footholds, np.array([0.0, 0.15, 0.2, 0.5]))
    assert others.shape == (4, 3, 3)
    # RF at 0.0: LF and LH have no sample yet, RH never touches down
    assert np.isnan(others[0]).all()
    # LH at 0.15: LF unknown, RF's sample at 0.1 (its second), RH unknown
    assert np.isnan(others[1, 0]).all() and np.isnan(others[1, 2]).all()
    np.testing.assert_allclose(others[1, 1], (1.0, 0.001, FOOT_RADIUS_M))
    # LF at 0.2: RF's sample at exactly 0.2 counts; LH's contact point (no centre) at 0.15
    np.testing.assert_allclose(others[2, 0], (1.0, 0.002, FOOT_RADIUS_M))
    np.testing.assert_allclose(others[2, 1], (2.0, 0.0, 0.0))
    assert np.isnan(others[2, 2]).all()
    # RF at 0.5: LF lifted off at 0.3 (its last sample), LH at 0.25
    np.testing.assert_allclose(others[3, 0], (3.0, 0.001, FOOT_RADIUS_M))
    np.testing.assert_allclose(others[3, 1], (2.0, 0.001, 0.0))


def test_a_nan_time_gives_nan_and_no_footholds_give_an_empty_array():
    footholds = [_foothold(0, 'RF', [0.0], 1.0), _foothold(1, 'LF', [0.1], 2.0)]
    others = other_feet_at(footholds, np.array([np.nan, 0.1]))
    assert np.isnan(others[0]).all()
    np.testing.assert_allclose(others[1, 0], (1.0, 0.0, FOOT_RADIUS_M))
    assert other_feet_at([], np.zeros(0)).shape == (0, 3, 3)


def test_run_rows_give_the_stance_of_a_walking_crawl():
    rng = np.random.default_rng(3)
    recording = synthetic_recording('t', 'r', '2024-01-01', 24, rng, slip_m=np.zeros(24))

    class Terrain:
        heights_m = synthetic_terrain(129)
        resolution_m = 0.02

    columns, _ = run_rows(recording, Terrain(), DatasetConfig(), 'r@x')
    others = columns['other_feet_position_m']
    assert others.shape == (24, 3, 3)
    late = others[8:]  # every foot has stood once
    assert np.isfinite(late).all()
    # the other feet of a crawl stance lie 0.4 m (sideways) to 0.72 m (diagonal) away
    distance = np.linalg.norm(late - columns['foot_touchdown_position_m'][8:, None, :], axis=2)
    assert distance.min() == pytest.approx(0.4, abs=0.05)
    assert distance.max() == pytest.approx(np.hypot(0.6, 0.4), abs=0.1)
