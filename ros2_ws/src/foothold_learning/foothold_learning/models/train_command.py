"""`foothold train`: dataset -> split -> fitted SVR or CNN -> model files with full metadata."""

from __future__ import annotations

import platform
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import sklearn
import torch

from foothold_learning.artifacts import atomic_path, check_writable, read_json
from foothold_learning.dataset.reader import FootholdDataset, load_dataset
from foothold_learning.errors import ModelFileError
from foothold_learning.evaluation.metrics import regression_metrics
from foothold_learning.evaluation.scorecard import KINDS, training_baseline
from foothold_learning.models.cnn import CNN_META, CnnConfig, export_onnx, save_cnn
from foothold_learning.models.cnn_training import CnnRegressor, CnnTrainConfig
from foothold_learning.models.model_inputs import (
    INPUTS_PATCH,
    INPUTS_STATE,
    check_inputs,
    dataset_direction,
    dataset_state,
)
from foothold_learning.models.predictors import RowPredictor, rows_predictor
from foothold_learning.models.splits import SET_NAMES, SplitConfig, Splits, make_splits
from foothold_learning.models.svr import SVR_META, SvrConfig, fit_svr, save_svr

MODELS = ('svr', 'cnn')
SPLIT_FILE = '{model}_split.npz'
TRAINING_FIGURE = 'cnn_training.png'
ONNX_FILE = 'cnn.onnx'


def save_splits(path: Path, splits: Splits, overwrite: bool = False) -> Path:
    """Write the row indices of every set (natural and balanced) to an .npz file."""
    arrays = {
        f'{kind}_{name}': getattr(splits, kind)[name]
        for kind in ('natural', 'balanced')
        for name in SET_NAMES
    }
    with atomic_path(path, overwrite) as tmp, open(tmp, 'wb') as stream:
        np.savez(stream, **arrays)
    return path


def load_splits(path: Path) -> dict[str, dict[str, np.ndarray]]:
    """Read an .npz written by save_splits: {'natural'|'balanced': {set name: indices}}."""
    if not path.is_file():
        raise ModelFileError(f'{path} is missing; retrain the model to write it')
    with np.load(path) as data:
        return {
            kind: {name: data[f'{kind}_{name}'] for name in SET_NAMES}
            for kind in ('natural', 'balanced')
        }


def _inputs(dataset: FootholdDataset, model: str) -> np.ndarray:
    """What each model reads: metres for the SVR features, normalised patches for the CNN."""
    return dataset.heightmap_raw_m if model == 'svr' else dataset.heightmap


def set_metrics(predict_rows: RowPredictor, dataset: FootholdDataset, splits: Splits) -> dict:
    """Metrics of one model and of the training-mean predictor on every non-empty set.

    The mean predictor of a set is the mean of the training set of the same kind (natural or
    rebalanced), see scorecard.py.
    """
    out = {}
    for kind in KINDS:
        sets = getattr(splits, kind)
        baseline = training_baseline(dataset.slip_m, sets['train'], kind)
        for name, rows in sets.items():
            if rows.size:
                target = dataset.slip_m[rows]
                out[f'{name}_{kind}'] = {
                    **regression_metrics(predict_rows(rows), target, baseline.mean_m),
                    'mean_from': baseline.train_set,
                }
    return out


def _common_metadata(dataset: FootholdDataset, splits: Splits, seed: int) -> dict:
    """Provenance shared by both model sidecars."""
    return {
        'dataset': {
            'path': str(Path(dataset.path).resolve()),
            'sha256': dataset.sha256,
            'builder_version': dataset.builder_version,
            'n_rows': len(dataset),
            'heightmap_scale_m': dataset.heightmap_scale_m,
            'pixel_pitch_m': dataset.pixel_pitch_m,
            'target': dataset.target,
            'patch_centre': dataset.patch_centre,
        },
        'split': splits.summary(),
        'seed': seed,
        'versions': {
            'python': platform.python_version(),
            'numpy': np.__version__,
            'sklearn': sklearn.__version__,
            'torch': torch.__version__,
        },
        'created_unix_s': time.time(),
    }


def train(
    dataset_path: str | Path,
    model: str,
    out_dir: str | Path,
    split_config: SplitConfig | None = None,
    svr_config: SvrConfig | None = None,
    cnn_config: CnnConfig | None = None,
    cnn_train: CnnTrainConfig | None = None,
    overwrite: bool = False,
    progress: bool = True,
    dataset: FootholdDataset | None = None,
    inputs: str = INPUTS_PATCH,
) -> dict:
    """Train one model on the training set and write its files into out_dir; returns sidecar.

    `inputs` 'patch+state' adds the robot state (model_inputs); the dataset must have it.
    """
    check_inputs(inputs)
    split_config, svr_config = split_config or SplitConfig(), svr_config or SvrConfig()
    cnn_config, cnn_train = cnn_config or CnnConfig(), cnn_train or CnnTrainConfig()
    if model not in MODELS:
        raise ValueError(f'model must be one of {MODELS}, not {model!r}')
    out_dir = Path(out_dir)
    meta_name = SVR_META if model == 'svr' else CNN_META
    check_writable(out_dir / meta_name, overwrite)
    out_dir.mkdir(parents=True, exist_ok=True)
    dataset = dataset if dataset is not None else load_dataset(dataset_path)
    state = dataset_state(dataset) if inputs == INPUTS_STATE else None
    splits = make_splits(dataset, split_config)
    train_rows, val_rows = splits.balanced['train'], splits.balanced['val']
    patches = _inputs(dataset, model)
    metadata = _common_metadata(dataset, splits, split_config.seed)
    if state is not None:
        used = np.concatenate([train_rows, val_rows])
        metadata['state_rows_incomplete'] = int((~np.isfinite(state[used]).all(axis=1)).sum())
    started = time.perf_counter()
    if model == 'svr':
        pipeline, grid = fit_svr(
            patches[train_rows],
            dataset.slip_m[train_rows],
            dataset.run_id[train_rows],
            svr_config,
            state=None if state is None else state[train_rows],
        )
        metadata.update(
            config=asdict(svr_config), grid_search=grid, fit_seconds=time.perf_counter() - started
        )
        metadata['metrics'] = set_metrics(rows_predictor(pipeline, dataset), dataset, splits)
        save_svr(out_dir, pipeline, metadata, overwrite)
    else:
        regressor = CnnRegressor(cnn_config, cnn_train, progress=progress).fit(
            patches[train_rows],
            dataset.slip_m[train_rows],
            patches[val_rows],
            dataset.slip_m[val_rows],
            state=None if state is None else state[train_rows],
            val_state=None if state is None else state[val_rows],
            direction_rad=(
                dataset_direction(dataset)[train_rows] if cnn_train.direction_weight > 0 else None
            ),
        )
        metadata.update(
            train_config=asdict(cnn_train),
            history=regressor.history_,
            best_epoch=regressor.best_epoch_,
            epochs_run=regressor.n_epochs_run_,
            fit_seconds=time.perf_counter() - started,
            onnx_export=export_onnx(regressor.model_, out_dir / ONNX_FILE),
        )
        metadata['metrics'] = set_metrics(rows_predictor(regressor, dataset), dataset, splits)
        save_cnn(out_dir, regressor.model_, metadata, overwrite)
        from foothold_learning.reporting.figures import plot_training_curve

        plot_training_curve(regressor.history_, regressor.best_epoch_, out_dir / TRAINING_FIGURE)
    save_splits(out_dir / SPLIT_FILE.format(model=model), splits, overwrite)
    return read_json(out_dir / meta_name)
