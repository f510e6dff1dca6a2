"""Classifiers of the outcome label (`--target failure`): P(failure) of a foothold's patch.

- The SVR line: the SVR's 5 patch features -> StandardScaler -> logistic regression
  (scikit-learn LogisticRegression, L2). A logistic model's probabilities are calibrated on
  the distribution it was fitted on, where an SVC would need a separate Platt scaling fit.
- The CNN: the same net with its single linear output read as a logit, trained with binary
  cross-entropy (BCEWithLogitsLoss), early stopping on the validation log loss.
Both are fitted on the natural (not rebalanced) training set, so their probabilities are
those of the real failure rate; the rebalanced sets are still scored (ranking does not care).
The files are the regression models' (svr.joblib / cnn.pt with their sidecars); the sidecar
says `output`: a probability (SVR line) or a logit (CNN).
"""

from __future__ import annotations

import numpy as np
import torch
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import log_loss
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from torch import nn

from foothold_learning.models.cnn import FootholdCnn, predict_patches
from foothold_learning.models.cnn_training import CnnEstimator, fit_best_epoch
from foothold_learning.models.svr import PatchFeatures

LOGISTIC_C = 1.0  # scikit-learn's default L2 strength; the 5 features are standardised
LOGISTIC_MAX_ITER = 1000
OUTPUT_PROBABILITY = 'probability of failure'
OUTPUT_LOGIT = 'logit of the probability of failure (apply a sigmoid)'
PROBABILITY_CLIP = 1e-6  # log loss of a 0 or 1 probability is infinite


def make_failure_logistic(seed: int = 0) -> Pipeline:
    """The unfitted features -> scaler -> logistic regression pipeline."""
    return Pipeline(
        [
            ('features', PatchFeatures()),
            ('scaler', StandardScaler()),
            (
                'logistic',
                LogisticRegression(C=LOGISTIC_C, max_iter=LOGISTIC_MAX_ITER, random_state=seed),
            ),
        ]
    )


def fit_failure_logistic(patches_m: np.ndarray, failure: np.ndarray, seed: int = 0) -> Pipeline:
    """Fit on raw patches (metres) and 0/1 labels; needs both classes."""
    labels = np.asarray(failure) > 0.5
    return make_failure_logistic(seed).fit(patches_m, labels)


def logistic_probability(pipeline: Pipeline, patches_m: np.ndarray) -> np.ndarray:
    """P(failure) of each patch from a fitted pipeline."""
    return pipeline.predict_proba(patches_m)[:, list(pipeline.classes_).index(True)]


def sigmoid(logit: np.ndarray) -> np.ndarray:
    """1 / (1 + exp(-logit)), float64."""
    return 1.0 / (1.0 + np.exp(-np.asarray(logit, dtype=np.float64)))


def cnn_probability(model: FootholdCnn, heightmaps: np.ndarray) -> np.ndarray:
    """P(failure) of each normalised patch from a CNN trained by CnnFailureClassifier."""
    return sigmoid(predict_patches(model, heightmaps))


def _log_loss(probability: np.ndarray, failure: np.ndarray) -> float:
    p = np.clip(probability, PROBABILITY_CLIP, 1.0 - PROBABILITY_CLIP)
    return float(log_loss(np.asarray(failure) > 0.5, p, labels=[False, True]))


class CnnFailureClassifier(CnnEstimator):
    """sklearn-style: fit(heightmaps, failure) returns self; the net outputs a logit."""

    def fit(
        self,
        heightmaps: np.ndarray,
        failure: np.ndarray,
        val_heightmaps: np.ndarray | None = None,
        val_failure: np.ndarray | None = None,
    ) -> CnnFailureClassifier:
        """Adam on BCE; keep the weights of the epoch with the lowest validation log loss."""
        cfg = self._seeded()
        labels = (np.asarray(failure) > 0.5).astype(np.float32)
        model = FootholdCnn(self.config, 0.0, 1.0)  # no scaling: the output is the logit
        has_val = val_heightmaps is not None and len(val_heightmaps) > 0

        def record(net: FootholdCnn) -> tuple[dict, float]:
            out = {'train_log_loss': _log_loss(cnn_probability(net, heightmaps), labels)}
            if has_val:
                out['val_log_loss'] = _log_loss(cnn_probability(net, val_heightmaps), val_failure)
                return out, out['val_log_loss']
            return out, out['train_log_loss']

        bce = nn.BCEWithLogitsLoss()

        def batch_loss(net: FootholdCnn, batch: list[torch.Tensor]) -> torch.Tensor:
            batch_x, batch_y = batch
            return bce(net.forward_standardised(batch_x), batch_y)

        inputs = torch.from_numpy(np.ascontiguousarray(heightmaps, dtype=np.float32))
        self.history_, self.best_epoch_ = fit_best_epoch(
            model,
            (inputs, torch.from_numpy(labels)),
            batch_loss,
            record,
            cfg,
            has_val,
            self.progress,
        )
        self.model_ = model.eval()
        self.n_epochs_run_ = len(self.history_)
        return self

    def predict_proba(self, heightmaps: np.ndarray) -> np.ndarray:
        """P(failure) of each patch."""
        return cnn_probability(self.model_, heightmaps)
