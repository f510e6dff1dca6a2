"""Seeded CNN training (Adam, MSE) with per-epoch RMSE history and best-epoch early stopping."""

from __future__ import annotations

import copy
from collections.abc import Callable

import numpy as np
import torch
from torch import nn
from torch.utils.data import DataLoader, TensorDataset
from tqdm import tqdm

from foothold_learning.contract import HEAVY_SLIP_BOUNDARY_M
from foothold_learning.evaluation.metrics import rmse
from foothold_learning.models.cnn import FootholdCnn, predict_patches
from foothold_learning.models.model_configs import CnnConfig, CnnTrainConfig
from foothold_learning.models.model_inputs import StateScaler
from foothold_learning.runtime import warn_if_spinning


def _direction_targets(direction_rad: np.ndarray | None, slip_m: np.ndarray) -> tuple:
    """(cos, sin) targets and the heavy-slip mask of the auxiliary direction loss."""
    if direction_rad is None:
        raise ValueError('direction_weight > 0 needs the slip direction of every row')
    angle = np.asarray(direction_rad, dtype=np.float64)
    heavy = (slip_m > HEAVY_SLIP_BOUNDARY_M) & np.isfinite(angle)
    unit = np.nan_to_num(np.column_stack((np.cos(angle), np.sin(angle))))
    return (
        torch.from_numpy(unit.astype(np.float32)),
        torch.from_numpy(heavy.astype(np.float32)),
    )


class CnnEstimator:
    """What the CNN's estimators share: config in __init__, seeded torch set-up in fit."""

    def __init__(
        self,
        config: CnnConfig | None = None,
        train_config: CnnTrainConfig | None = None,
        progress: bool = True,
    ):
        self.config = config or CnnConfig()
        self.train_config = train_config or CnnTrainConfig()
        self.progress = progress

    def _seeded(self) -> CnnTrainConfig:
        """Set torch's threads and seed for a fit; returns the training config."""
        cfg = self.train_config
        warn_if_spinning(cfg.threads)
        torch.set_num_threads(cfg.threads)
        torch.manual_seed(cfg.seed)
        return cfg


class CnnRegressor(CnnEstimator):
    """sklearn-style wrapper: fit(heightmaps, slip_m) returns self; learned attrs end in _."""

    def fit(
        self,
        heightmaps: np.ndarray,
        slip_m: np.ndarray,
        val_heightmaps: np.ndarray | None = None,
        val_slip_m: np.ndarray | None = None,
        state: np.ndarray | None = None,
        val_state: np.ndarray | None = None,
        direction_rad: np.ndarray | None = None,
    ) -> CnnRegressor:
        """Train; keep the weights of the epoch with the lowest validation RMSE (or the last).

        With `state` (N, 18 raw robot-state values) the net gets its vector branch, whose
        standardisation is fitted on this training state. With train_config.direction_weight
        > 0, `direction_rad` (N,) is the slip direction in the body frame: the auxiliary
        target, learnt on the heavy slips (slip > HEAVY_SLIP_BOUNDARY_M) only.
        """
        cfg = self._seeded()
        slip = np.asarray(slip_m, dtype=np.float64)
        mean, std = float(slip.mean()), float(slip.std()) or 1.0
        inputs = torch.from_numpy(np.ascontiguousarray(heightmaps, dtype=np.float32))
        tensors = (inputs,)
        with_direction = cfg.direction_weight > 0
        if state is None:
            model = FootholdCnn(self.config, mean, std, direction_output=with_direction)
        else:
            state = np.asarray(state, dtype=np.float32)
            model = FootholdCnn(
                self.config,
                mean,
                std,
                state_features=state.shape[1],
                direction_output=with_direction,
            )
            model.set_state_scaler(StateScaler.fit(state))
            tensors = (inputs, torch.from_numpy(np.ascontiguousarray(state)))
        targets = torch.from_numpy(((slip - mean) / std).astype(np.float32))
        extra = _direction_targets(direction_rad, slip) if with_direction else ()
        mse = nn.MSELoss()

        def batch_loss(net: FootholdCnn, batch: list[torch.Tensor]) -> torch.Tensor:
            if not with_direction:
                *batch_x, batch_y = batch
                return mse(net.forward_standardised(*batch_x), batch_y)
            *batch_x, batch_y, unit, heavy = batch
            slip_out, direction = net.forward_with_direction(*batch_x)
            # squared error of (cos, sin) on the heavy slips of the batch only
            error = ((direction - unit) ** 2).sum(dim=1) * heavy
            aux = error.sum() / heavy.sum().clamp(min=1.0)
            return mse(slip_out, batch_y) + cfg.direction_weight * aux

        has_val = val_heightmaps is not None and len(val_heightmaps) > 0

        def record(net: FootholdCnn) -> tuple[dict, float]:
            out = {'train_rmse_m': rmse(predict_patches(net, heightmaps, state=state), slip)}
            if not has_val:
                return out, out['train_rmse_m']
            predicted = predict_patches(net, val_heightmaps, state=val_state)
            out['val_rmse_m'] = rmse(predicted, val_slip_m)
            return out, out['val_rmse_m']

        history, best_epoch = fit_best_epoch(
            model, (*tensors, targets, *extra), batch_loss, record, cfg, has_val, self.progress
        )
        self.history_ = history
        self.best_epoch_ = best_epoch
        self.model_ = model.eval()
        self.n_epochs_run_ = len(self.history_)
        return self

    def predict(self, heightmaps: np.ndarray, state: np.ndarray | None = None) -> np.ndarray:
        """Predicted slip in metres (`state` for a net trained with it)."""
        return predict_patches(self.model_, heightmaps, state=state)


def fit_best_epoch(
    model: FootholdCnn,
    tensors: tuple[torch.Tensor, ...],
    batch_loss: Callable[[FootholdCnn, list[torch.Tensor]], torch.Tensor],
    record: Callable[[FootholdCnn], tuple[dict, float]],
    cfg: CnnTrainConfig,
    has_val: bool,
    progress: bool = True,
) -> tuple[list[dict], int]:
    """Adam on `batch_loss(model, batch)` over seeded batches of `tensors`; after each epoch
    `record(model)` gives the epoch's logged values and its score (lower is better; the
    validation one when there is a validation set). The weights of the best-scoring epoch
    are kept (early stopping after cfg.patience_epochs without improvement). Returns the
    history and the kept epoch (the last one without a validation set)."""
    generator = torch.Generator().manual_seed(cfg.seed)
    loader = DataLoader(
        TensorDataset(*tensors), batch_size=cfg.batch_size, shuffle=True, generator=generator
    )
    optimiser = torch.optim.Adam(
        model.parameters(), lr=cfg.learning_rate, weight_decay=cfg.weight_decay
    )
    history: list[dict] = []
    best_score, best_state, best_epoch, stale = np.inf, None, 0, 0
    epochs = tqdm(
        range(1, cfg.epochs + 1), desc='cnn', unit='epoch', disable=not progress, leave=False
    )
    for epoch in epochs:
        model.train()
        for batch in loader:
            optimiser.zero_grad()
            batch_loss(model, batch).backward()
            optimiser.step()
        values, score = record(model)
        history.append({'epoch': epoch, **values})
        epochs.set_postfix({k: f'{v:.4f}' for k, v in values.items()})
        if score < best_score:
            best_score, best_epoch, stale = score, epoch, 0
            best_state = copy.deepcopy(model.state_dict())
        else:
            stale += 1
            if has_val and cfg.patience_epochs and stale >= cfg.patience_epochs:
                break
    if has_val and best_state is not None:
        model.load_state_dict(best_state)
    return history, best_epoch if has_val else history[-1]['epoch']
