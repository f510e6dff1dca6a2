"""Splits by run cannot leak; the holdout terrain is test only; rebalancing counts."""

from __future__ import annotations

import numpy as np
import pytest

from foothold_learning.dataset.reader import filter_mask, load_dataset
from foothold_learning.errors import SplitError
from foothold_learning.models.splits import SplitConfig, make_splits, rebalance
from foothold_testing.synthetic_datasets import SyntheticConfig, write_synthetic

CONFIG = SyntheticConfig(n_terrains=3, runs_per_terrain=10, seed=11)


@pytest.fixture(scope='module')
def dataset(tmp_path_factory):
    """A dataset of 3 terrains x 10 runs."""
    return load_dataset(write_synthetic(tmp_path_factory.mktemp('splits') / 'd.h5', CONFIG))


def test_rebalance_keeps_all_heavy_and_as_many_little_slip_rows():
    slip = np.r_[np.full(50, 0.005), np.full(10, 0.05), [0.02]]  # 0.02 counts as little
    keep, counts = rebalance(slip, 0.02, seed=1)
    assert (counts.n_little, counts.n_heavy, counts.n_little_kept) == (51, 10, 10)
    assert counts.n_kept == keep.size == 20
    assert set(np.flatnonzero(slip > 0.02)) <= set(keep)
    again, _ = rebalance(slip, 0.02, seed=1)
    other, _ = rebalance(slip, 0.02, seed=2)
    np.testing.assert_array_equal(keep, again)
    assert not np.array_equal(keep, other)


def test_rebalance_drops_nothing_when_heavy_slip_dominates():
    slip = np.r_[np.full(3, 0.001), np.full(8, 0.04)]
    keep, counts = rebalance(slip, 0.02, seed=0)
    assert keep.size == 11 and counts.n_little_kept == 3


def test_boundary_is_a_parameter():
    slip = np.linspace(0.0, 0.1, 101)
    _, counts = rebalance(slip, 0.05, seed=0)
    assert counts.n_heavy == 50


def test_no_run_is_in_two_sets_and_sets_cover_the_filtered_rows(dataset):
    splits = make_splits(dataset, SplitConfig(seed=3))
    for kind in (splits.natural, splits.balanced):
        runs = {name: set(dataset.run_id[rows]) for name, rows in kind.items()}
        assert not runs['train'] & runs['val']
        assert not runs['train'] & runs['test']
        assert not runs['val'] & runs['test']
        rows = np.concatenate(list(kind.values()))
        assert rows.size == np.unique(rows).size
    natural = np.sort(np.concatenate(list(splits.natural.values())))
    np.testing.assert_array_equal(natural, np.flatnonzero(filter_mask(dataset)))
    for name in ('train', 'val', 'test'):
        assert set(splits.balanced[name]) <= set(splits.natural[name])


def test_validation_is_about_a_fifth_of_the_footholds(dataset):
    splits = make_splits(dataset, SplitConfig(val_fraction=0.2, test_fraction=0.1, seed=0))
    total = sum(v.size for v in splits.natural.values())
    assert 0.12 < splits.natural['val'].size / total < 0.3
    assert 0.04 < splits.natural['test'].size / total < 0.2


def test_holdout_terrain_is_the_whole_test_set_and_absent_from_training(dataset):
    splits = make_splits(dataset, SplitConfig(holdout_terrain='terrain01', seed=0))
    held = np.flatnonzero(filter_mask(dataset) & (dataset.terrain_id == 'terrain01'))
    np.testing.assert_array_equal(splits.natural['test'], held)
    for name in ('train', 'val'):
        assert 'terrain01' not in set(dataset.terrain_id[splits.natural[name]])
    assert set(dataset.terrain_id[splits.balanced['test']]) == {'terrain01'}


def test_unknown_holdout_terrain_lists_the_known_ones(dataset):
    with pytest.raises(SplitError, match='terrain00'):
        make_splits(dataset, SplitConfig(holdout_terrain='mars'))


def test_splits_are_reproducible_from_the_seed(dataset):
    a, b = make_splits(dataset, SplitConfig(seed=5)), make_splits(dataset, SplitConfig(seed=5))
    c = make_splits(dataset, SplitConfig(seed=6))
    assert a.fingerprint() == b.fingerprint() != c.fingerprint()


def test_rebalancing_counts_are_reported_per_set(dataset):
    splits = make_splits(dataset, SplitConfig(seed=0, boundary_m=0.02))
    for name, counts in splits.counts.items():
        rows = splits.natural[name]
        assert counts.n_heavy == int((dataset.slip_m[rows] > 0.02).sum())
        assert splits.balanced[name].size == counts.n_kept
    summary = splits.summary()
    assert summary['rebalance']['train']['n_heavy'] == splits.counts['train'].n_heavy
