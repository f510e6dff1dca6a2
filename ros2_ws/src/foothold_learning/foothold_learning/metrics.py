"""Regression metrics of a slip scorer against the mean predictor (thesis chapter 5 table)."""

from __future__ import annotations

import numpy as np


def rmse(prediction: np.ndarray, target: np.ndarray) -> float:
    """Root mean squared error (NaN-free inputs)."""
    diff = np.asarray(prediction, dtype=np.float64) - np.asarray(target, dtype=np.float64)
    return float(np.sqrt(np.mean(diff * diff)))


def mae(prediction: np.ndarray, target: np.ndarray) -> float:
    """Mean absolute error."""
    diff = np.asarray(prediction, dtype=np.float64) - np.asarray(target, dtype=np.float64)
    return float(np.mean(np.abs(diff)))


def regression_metrics(prediction: np.ndarray, target: np.ndarray,
                       train_mean_m: float) -> dict:
    """RMSE and MAE of a prediction, of the training-mean predictor, and the RMSE ratio."""
    target = np.asarray(target, dtype=np.float64)
    mean_prediction = np.full(target.shape, train_mean_m)
    model_rmse, mean_rmse = rmse(prediction, target), rmse(mean_prediction, target)
    return {'n': int(target.size), 'rmse_m': model_rmse, 'mae_m': mae(prediction, target),
            'mean_rmse_m': mean_rmse, 'mean_mae_m': mae(mean_prediction, target),
            'rmse_ratio_to_mean': model_rmse / mean_rmse if mean_rmse > 0 else float('nan')}
