"""Regression and heavy-slip ranking metrics of a slip scorer (thesis chapter 5).

Regression metrics compare a model with a constant predictor (the training mean of the same
kind of set, see scorecard.py). Ranking metrics ask what a planner asks: does the model put
the heavy slips (label > boundary) at the risky end? They are scikit-learn's ROC-AUC and
average precision, plus the heavy-slip rate among the footholds ranked safest and riskiest.
"""

from __future__ import annotations

import numpy as np
from sklearn.metrics import average_precision_score, roc_auc_score

TAIL_FRACTION = 0.1  # the safest / riskiest 10 % of footholds a model ranks
MIN_SET_FOOTHOLDS = 50  # fewer footholds: a set's ratios say nothing
MIN_SET_HEAVY = 10  # fewer heavy slips: its ratios and rankings say nothing


def rmse(prediction: np.ndarray, target: np.ndarray) -> float:
    """Root mean squared error (NaN-free inputs)."""
    diff = np.asarray(prediction, dtype=np.float64) - np.asarray(target, dtype=np.float64)
    return float(np.sqrt(np.mean(diff * diff)))


def mae(prediction: np.ndarray, target: np.ndarray) -> float:
    """Mean absolute error."""
    diff = np.asarray(prediction, dtype=np.float64) - np.asarray(target, dtype=np.float64)
    return float(np.mean(np.abs(diff)))


def regression_metrics(prediction: np.ndarray, target: np.ndarray, train_mean_m: float) -> dict:
    """RMSE and MAE of a prediction, of the training-mean predictor, and the RMSE ratio.

    `train_mean_m` must be the mean of the training set of the same kind as the target set
    (natural for natural sets, rebalanced for rebalanced ones), or the ratio flatters.
    """
    target = np.asarray(target, dtype=np.float64)
    mean_prediction = np.full(target.shape, train_mean_m)
    model_rmse, mean_rmse = rmse(prediction, target), rmse(mean_prediction, target)
    return {
        'n': int(target.size),
        'rmse_m': model_rmse,
        'mae_m': mae(prediction, target),
        'mean_rmse_m': mean_rmse,
        'mean_mae_m': mae(mean_prediction, target),
        'rmse_ratio_to_mean': model_rmse / mean_rmse if mean_rmse > 0 else float('nan'),
    }


def size_warning(n: int, n_heavy: int) -> str | None:
    """Why a set is too small to say anything, or None when it is big enough."""
    if n >= MIN_SET_FOOTHOLDS and n_heavy >= MIN_SET_HEAVY:
        return None
    return (
        f'too small to say anything: {n} footholds, {n_heavy} heavy slips (needs >= '
        f'{MIN_SET_FOOTHOLDS} footholds and >= {MIN_SET_HEAVY} heavy slips)'
    )


def tail_heavy_rate(
    score: np.ndarray, heavy: np.ndarray, fraction: float, riskiest: bool
) -> float:
    """Heavy-slip rate among the `fraction` of footholds with the lowest (or highest) score.

    Ties at the cut are shared out as their average (the expected rate under a random
    tie-break), so a constant score gets exactly the base rate instead of a row-order artefact.
    """
    score = np.asarray(score, dtype=np.float64)
    heavy = np.asarray(heavy, dtype=np.float64)
    if riskiest:
        score = -score
    k = max(1, int(np.ceil(fraction * score.size)))
    cut = np.partition(score, k - 1)[k - 1]
    below, at_cut = score < cut, score == cut
    from_ties = (k - int(below.sum())) * heavy[at_cut].mean()
    return float((heavy[below].sum() + from_ties) / k)


def ranking_metrics(
    score: np.ndarray, target: np.ndarray, boundary_m: float, tail_fraction: float = TAIL_FRACTION
) -> dict:
    """ROC-AUC, average precision and tail heavy-slip rates for 'heavy slip' = label > boundary.

    A higher score means riskier. AUC and AP are None when the set has only one class.
    """
    heavy = np.asarray(target) > boundary_m
    both_classes = 0 < int(heavy.sum()) < heavy.size
    return {
        'roc_auc': float(roc_auc_score(heavy, score)) if both_classes else None,
        'average_precision': (
            float(average_precision_score(heavy, score)) if both_classes else None
        ),
        'heavy_rate_safest': tail_heavy_rate(score, heavy, tail_fraction, riskiest=False),
        'heavy_rate_riskiest': tail_heavy_rate(score, heavy, tail_fraction, riskiest=True),
    }
