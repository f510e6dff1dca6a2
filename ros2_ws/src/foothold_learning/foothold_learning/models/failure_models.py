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

import copy

import numpy as np
import torch
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import log_loss
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from torch import nn
from torch.utils.data import DataLoader, TensorDataset
from tqdm import tqdm

from foothold_learning.models.cnn import FootholdCnn, predict_patches
from foothold_learning.models.model_configs import CnnConfig, CnnTrainConfig
from foothold_learning.models.svr import PatchFeatures
from foothold_learning.runtime import warn_if_spinning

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


class CnnFailureClassifier:
    """sklearn-style: fit(heightmaps, failure) returns self; the net outputs a logit."""

    def __init__(
        self,
        config: CnnConfig | None = None,
        train_config: CnnTrainConfig | None = None,
        progress: bool = True,
    ):
        self.config = config or CnnConfig()
        self.train_config = train_config or CnnTrainConfig()
        self.progress = progress

    def fit(
        self,
        heightmaps: np.ndarray,
        failure: np.ndarray,
        val_heightmaps: np.ndarray | None = None,
        val_failure: np.ndarray | None = None,
    ) -> CnnFailureClassifier:
        """Adam on BCE; keep the weights of the epoch with the lowest validation log loss."""
        cfg = self.train_config
        warn_if_spinning(cfg.threads)
        torch.set_num_threads(cfg.threads)
        torch.manual_seed(cfg.seed)
        generator = torch.Generator().manual_seed(cfg.seed)
        labels = (np.asarray(failure) > 0.5).astype(np.float32)
        model = FootholdCnn(self.config, 0.0, 1.0)  # no scaling: the output is the logit
        loader = DataLoader(
            TensorDataset(
                torch.from_numpy(np.ascontiguousarray(heightmaps, dtype=np.float32)),
                torch.from_numpy(labels),
            ),
            batch_size=cfg.batch_size,
            shuffle=True,
            generator=generator,
        )
        optimiser = torch.optim.Adam(
            model.parameters(), lr=cfg.learning_rate, weight_decay=cfg.weight_decay
        )
        loss_fn = nn.BCEWithLogitsLoss()
        has_val = val_heightmaps is not None and len(val_heightmaps) > 0
        history: list[dict] = []
        best_score, best_state, best_epoch, stale = np.inf, None, 0, 0
        epochs = tqdm(
            range(1, cfg.epochs + 1), desc='cnn', unit='epoch', disable=not self.progress
        )
        for epoch in epochs:
            model.train()
            for batch_x, batch_y in loader:
                optimiser.zero_grad()
                loss = loss_fn(model.forward_standardised(batch_x), batch_y)
                loss.backward()
                optimiser.step()
            record = {
                'epoch': epoch,
                'train_log_loss': _log_loss(cnn_probability(model, heightmaps), labels),
            }
            score = record['train_log_loss']
            if has_val:
                val = cnn_probability(model, val_heightmaps)
                record['val_log_loss'] = score = _log_loss(val, val_failure)
            history.append(record)
            epochs.set_postfix({k: f'{v:.4f}' for k, v in record.items() if k != 'epoch'})
            if score < best_score:
                best_score, best_epoch, stale = score, epoch, 0
                best_state = copy.deepcopy(model.state_dict())
            else:
                stale += 1
                if has_val and cfg.patience_epochs and stale >= cfg.patience_epochs:
                    break
        if has_val and best_state is not None:
            model.load_state_dict(best_state)
        self.model_ = model.eval()
        self.history_ = history
        self.best_epoch_ = best_epoch if has_val else history[-1]['epoch']
        self.n_epochs_run_ = len(history)
        return self

    def predict_proba(self, heightmaps: np.ndarray) -> np.ndarray:
        """P(failure) of each patch."""
        return cnn_probability(self.model_, heightmaps)
