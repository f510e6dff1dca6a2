"""One evaluated set's scorecard: baselines of the same kind, regression and ranking metrics.

The constant baselines of a set come from the training set of the same kind: the natural
(filtered, not rebalanced) training set for natural sets, the rebalanced one for rebalanced
sets. Rebalancing moves the mean from ~12 mm to ~22 mm on real data, so a rebalanced mean on a
natural set is a biased constant that any model beats. The label is read only
through `dataset.slip_m` (the training label of the chosen target).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from foothold_learning.errors import SplitError
from foothold_learning.evaluation.metrics import (
    TAIL_FRACTION,
    ranking_metrics,
    regression_metrics,
    size_warning,
)

KINDS = ('balanced', 'natural')
BASELINES = ('mean', 'median')
TRAIN_SET_NAMES = {'balanced': 'rebalanced training set', 'natural': 'natural training set'}


@dataclass(frozen=True)
class Baseline:
    """Constant predictors taken from one training set."""

    kind: str  # 'natural' or 'balanced': which training set they come from
    train_set: str  # human-readable name of that set
    n_train: int
    mean_m: float
    median_m: float


def training_baseline(slip_m: np.ndarray, train_rows: np.ndarray, kind: str) -> Baseline:
    """Mean and median of the training label over `train_rows` (a set of the given kind)."""
    slip = np.asarray(slip_m, dtype=np.float64)[train_rows]
    if slip.size == 0:
        raise SplitError(
            f'the {TRAIN_SET_NAMES[kind]} is empty (rebalancing keeps as many '
            'little slips as heavy ones, and there are none above the boundary)'
            '; lower --boundary-m or pass --no-rebalance'
        )
    return Baseline(
        kind, TRAIN_SET_NAMES[kind], int(slip.size), float(slip.mean()), float(np.median(slip))
    )


def score_set(
    predictions: dict[str, np.ndarray],
    target: np.ndarray,
    baseline: Baseline,
    boundary_m: float,
    ranking: bool,
) -> dict:
    """Scorecard of one set: size, baselines, regression metrics, ranking (natural sets)."""
    target = np.asarray(target, dtype=np.float64)
    n_heavy = int((target > boundary_m).sum())
    constants = {'mean': baseline.mean_m, 'median': baseline.median_m}
    all_predictions = {name: np.full(target.size, value) for name, value in constants.items()}
    all_predictions.update(predictions)
    card = {
        'n': int(target.size),
        'n_heavy': n_heavy,
        'boundary_m': boundary_m,
        'heavy_rate': n_heavy / target.size if target.size else float('nan'),
        'baseline': asdict(baseline),
        'warning': size_warning(int(target.size), n_heavy),
        'regression': {
            name: regression_metrics(p, target, baseline.mean_m)
            for name, p in all_predictions.items()
        },
    }
    if ranking:
        card['tail_fraction'] = TAIL_FRACTION
        card['ranking'] = {
            name: ranking_metrics(p, target, boundary_m) for name, p in predictions.items()
        }
    return card


def score_splits(
    predict,
    slip_m: np.ndarray,
    splits: dict[str, dict[str, np.ndarray]],
    boundary_m: float,
    set_names: tuple[str, ...] = ('val', 'test'),
) -> dict:
    """{'<set>_<kind>': scorecard} for every non-empty set; ranking on natural sets.

    `predict(rows)` returns {model name: predicted slip} for dataset rows; `splits` maps
    'natural'/'balanced' to {set name: row indices}, with a 'train' entry for the baselines.
    """
    table = {}
    for kind in KINDS:
        baseline = training_baseline(slip_m, splits[kind]['train'], kind)
        for set_name in set_names:
            rows = splits[kind][set_name]
            if rows.size:
                table[f'{set_name}_{kind}'] = score_set(
                    predict(rows), slip_m[rows], baseline, boundary_m, ranking=kind == 'natural'
                )
    return table
