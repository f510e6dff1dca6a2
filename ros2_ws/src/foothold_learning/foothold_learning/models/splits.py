"""Leak-free train/validation/test splits by run (and by terrain), then per-set rebalancing.

Order of operations, and why the sets cannot overlap:
1. Rows flagged by the chosen filters are dropped.
2. Every *run* is assigned to exactly one set: all runs of `holdout_terrain` to test, the
   remaining runs shuffled (seeded) and cut into test (only without a holdout terrain),
   validation and training by foothold count. A row belongs to exactly one run, so every row is
   in at most one set; footholds of one run (strongly overlapping patches of consecutive
   steps) never straddle two sets.
3. Rebalancing (thesis 2.2.3) then only *drops* rows inside each set, so it cannot move or
   duplicate a row across sets. Training is rebalanced because that is what helps learning;
   validation and test are rebalanced too (own seed streams) to compare with the thesis table,
   and are also kept unbalanced ("natural") to report the scorer on the real distribution.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from foothold_learning import contract
from foothold_learning.dataset.reader import FootholdDataset, filter_mask
from foothold_learning.errors import SplitError

SLIP_BOUNDARY_M = contract.HEAVY_SLIP_BOUNDARY_M  # little slip <= 2 cm < heavy slip
VAL_FRACTION = 0.2  # thesis 4.1: validation is 20 % of the dataset
TEST_FRACTION = 0.1  # ours: a by-run test set the CNN's early stopping never saw
SET_NAMES = ('train', 'val', 'test')


@dataclass(frozen=True)
class SplitConfig:
    """How rows are filtered, split by run and rebalanced."""

    filters: tuple[str, ...] | None = None  # None: all filters of the dataset
    val_fraction: float = VAL_FRACTION  # of filtered footholds, whole runs
    test_fraction: float = TEST_FRACTION  # ignored when holdout_terrain is set
    holdout_terrain: str | None = None  # all of its footholds are the test set
    boundary_m: float = SLIP_BOUNDARY_M  # little slip <= boundary < heavy slip
    rebalance: bool = True
    seed: int = 0


@dataclass(frozen=True)
class RebalanceCounts:
    """Counts before and after dropping little-slip rows from one set."""

    n_little: int
    n_heavy: int
    n_little_kept: int
    boundary_m: float

    @property
    def n_kept(self) -> int:
        """Rows left after rebalancing."""
        return self.n_little_kept + self.n_heavy


@dataclass(frozen=True)
class Splits:
    """Row indices (into the dataset) of each set, rebalanced and natural."""

    config: SplitConfig
    n_rows: int
    n_filtered_out: int
    natural: dict[str, np.ndarray]  # filtered, split, not rebalanced
    balanced: dict[str, np.ndarray]  # what models learn and are compared on
    counts: dict[str, RebalanceCounts] = field(default_factory=dict)
    runs: dict[str, tuple[str, ...]] = field(default_factory=dict)

    def fingerprint(self) -> str:
        """Sha256 over all index arrays: two models with equal fingerprints saw equal splits."""
        digest = hashlib.sha256()
        for kind in (self.natural, self.balanced):
            for name in SET_NAMES:
                digest.update(name.encode())
                digest.update(np.ascontiguousarray(kind[name], dtype=np.int64).tobytes())
        return digest.hexdigest()

    def summary(self) -> dict:
        """JSON-friendly counts and config, saved next to every model."""
        return {
            'config': asdict(self.config),
            'n_rows': self.n_rows,
            'n_filtered_out': self.n_filtered_out,
            'natural': {k: int(v.size) for k, v in self.natural.items()},
            'balanced': {k: int(v.size) for k, v in self.balanced.items()},
            'rebalance': {k: asdict(v) for k, v in self.counts.items()},
            'n_runs': {k: len(v) for k, v in self.runs.items()},
            'fingerprint': self.fingerprint(),
        }


def rebalance(
    slip_m: np.ndarray, boundary_m: float = SLIP_BOUNDARY_M, seed: int | np.random.Generator = 0
) -> tuple[np.ndarray, RebalanceCounts]:
    """Positions to keep so little-slip rows are no more than heavy-slip rows (thesis 2.2.3).

    All heavy-slip rows (slip > boundary) stay; little-slip rows are sampled without
    replacement down to the heavy count. Returns sorted positions into `slip_m`.
    """
    rng = np.random.default_rng(seed)
    slip_m = np.asarray(slip_m)
    heavy = np.flatnonzero(slip_m > boundary_m)
    little = np.flatnonzero(slip_m <= boundary_m)
    n_keep = min(little.size, heavy.size)
    kept_little = rng.choice(little, size=n_keep, replace=False) if n_keep else little[:0]
    keep = np.sort(np.concatenate([heavy, kept_little]))
    return keep, RebalanceCounts(int(little.size), int(heavy.size), int(n_keep), boundary_m)


def _cut_runs(
    runs: np.ndarray, sizes: np.ndarray, fractions: Sequence[float], rng: np.random.Generator
) -> list[np.ndarray]:
    """Shuffle runs, cut them into groups of ~fraction of the rows each, plus the rest."""
    order = rng.permutation(runs.size)
    cumulative = np.cumsum(sizes[order])
    targets = np.cumsum(fractions) * cumulative[-1]
    groups, start = [], 0
    for fraction, target in zip(fractions, targets):
        stop = start
        if fraction > 0:
            stop = int(np.searchsorted(cumulative, target, side='left')) + 1
            stop = min(max(stop, start + 1), runs.size)
        groups.append(runs[order[start:stop]])
        start = stop
    groups.append(runs[order[start:]])
    return groups


def make_splits(dataset: FootholdDataset, config: SplitConfig = SplitConfig()) -> Splits:
    """Filter, split by run (holdout terrain to test) and rebalance each set; see module doc."""
    rng = np.random.default_rng(config.seed)
    keep = filter_mask(dataset, config.filters)
    rows = np.flatnonzero(keep)
    if rows.size == 0:
        raise SplitError('no footholds are left after filtering; choose fewer --filters')
    run_of_row = dataset.run_id[rows]
    runs, first, sizes = np.unique(run_of_row, return_index=True, return_counts=True)
    terrain_of_run = dataset.terrain_id[rows][first]
    if config.holdout_terrain is not None:
        if config.holdout_terrain not in set(terrain_of_run):
            raise SplitError(
                f'holdout terrain {config.holdout_terrain!r} has no filtered footholds; '
                f'pass one of {", ".join(sorted(str(t) for t in set(terrain_of_run)))}'
            )
        held = terrain_of_run == config.holdout_terrain
        test_runs = runs[held]
        val_runs, train_runs = _cut_runs(runs[~held], sizes[~held], [config.val_fraction], rng)
    else:
        test_runs, val_runs, train_runs = _cut_runs(
            runs, sizes, [config.test_fraction, config.val_fraction], rng
        )
    if train_runs.size == 0 or val_runs.size == 0:
        raise SplitError(f'{runs.size} runs are too few for a train and a validation set')
    assigned = {'train': train_runs, 'val': val_runs, 'test': test_runs}
    natural, balanced, counts = {}, {}, {}
    streams = rng.spawn(len(SET_NAMES))
    for name, stream in zip(SET_NAMES, streams):
        members = rows[np.isin(run_of_row, assigned[name])]
        natural[name] = members
        if config.rebalance:
            positions, counts[name] = rebalance(dataset.slip_m[members], config.boundary_m, stream)
            balanced[name] = members[positions]
        else:
            balanced[name] = members
    empty = [name for name in ('train', 'val') if balanced[name].size == 0]
    if config.rebalance and empty:
        raise SplitError(
            f'no footholds above the boundary {config.boundary_m:g} m in the '
            f'{" and ".join(empty)} set; lower --boundary-m or pass --no-rebalance'
        )
    return Splits(
        config=config,
        n_rows=len(dataset),
        n_filtered_out=int((~keep).sum()),
        natural=natural,
        balanced=balanced,
        counts=counts,
        runs={k: tuple(sorted(v)) for k, v in assigned.items()},
    )
