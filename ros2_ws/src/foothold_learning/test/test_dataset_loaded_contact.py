"""The slip label spans the loaded contact only: light scrapes at the ends are not stance."""

from __future__ import annotations

import numpy as np

from foothold_learning.contract import loaded_bounds

THRESHOLD_N = 10.0


def forces(*normal_n: float) -> np.ndarray:
    return np.column_stack([np.zeros(len(normal_n)), np.zeros(len(normal_n)), normal_n])


def test_light_contacts_at_touchdown_and_liftoff_are_excluded():
    # foothold 0: brush (3 N), stance, scrape (5 N); foothold 1: all loaded
    f = forces(3, 60, 80, 70, 5, 4, 50, 60, 55)
    first, last = loaded_bounds(f, np.array([0, 6]), np.array([6, 3]), THRESHOLD_N)
    assert first.tolist() == [1, 6] and last.tolist() == [3, 8]


def test_a_foothold_never_loaded_keeps_its_first_and_last_sample():
    f = forces(2, 3, 4, 90)
    first, last = loaded_bounds(f, np.array([0, 3]), np.array([3, 1]), THRESHOLD_N)
    assert first.tolist() == [0, 3] and last.tolist() == [2, 3]


def test_empty_footholds_between_others_do_not_shift_the_bounds():
    f = forces(50, 50, 1, 60)
    first, last = loaded_bounds(f, np.array([0, 2, 2]), np.array([2, 0, 2]), THRESHOLD_N)
    assert first[[0, 2]].tolist() == [0, 3] and last[[0, 2]].tolist() == [1, 3]
