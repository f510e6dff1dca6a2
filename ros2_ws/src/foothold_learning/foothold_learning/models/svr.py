"""SVR baseline (thesis 4.2): 5 features -> StandardScaler -> RBF SVR, as one sklearn Pipeline."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator
from dataclasses import asdict
from pathlib import Path

import joblib
import numpy as np
import torch
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.model_selection import GridSearchCV, GroupKFold
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVR

from foothold_learning.artifacts import (
    atomic_path,
    model_files,
    read_json,
    unreadable_file,
    write_json,
)
from foothold_learning.errors import ModelFileError
from foothold_learning.models.model_configs import SvrConfig
from foothold_learning.models.model_inputs import (
    INPUTS_PATCH,
    INPUTS_STATE,
    StateScaler,
    check_inputs,
    state_sidecar,
)
from foothold_learning.models.svr_features import (
    FEATURE_DEFINITION,
    FEATURE_NAMES,
    PATCH_SIZE_PX,
    patch_features,
)
from foothold_learning.state_inputs import STATE_FEATURE_NAMES

# Kernel entries per block (rows x support vectors), 1 MB in float64: the block stays in the
# CPU cache between the matmul, exp and mat-vec passes. Measured on 100k x 5876 entries, 2
# threads: 1 << 22 (32 MB, the old size) 2.0 s, 1 << 19 1.4 s, 1 << 17 1.2 s, 1 << 15 2.5 s.
PREDICT_BLOCK_ELEMENTS = 1 << 17
PROGRESS_ROWS = 1 << 16  # update a progress bar every this many rows (tqdm costs ~us)
SVR_FILE, SVR_META = 'svr.joblib', 'svr.json'


class PatchFeatures(TransformerMixin, BaseEstimator):
    """Stateless transformer: (N, 20, 20) patches in metres -> the 5 thesis features."""

    def fit(self, X, y=None):
        """Nothing to learn; returns self."""
        self.n_features_out_ = len(FEATURE_NAMES)
        return self

    def transform(self, X):
        """Compute the features (features.patch_features)."""
        return patch_features(X)

    def get_feature_names_out(self, input_features=None):
        """Feature names, for sklearn's introspection."""
        return np.asarray(FEATURE_NAMES, dtype=object)


class PatchStateFeatures(TransformerMixin, BaseEstimator):
    """(N, 400 + 18) rows [patch in metres, flattened; robot state] -> the 5 patch features
    followed by the 18 state features (svr_rows builds the rows). A NaN state value (a foot
    not known yet) becomes the training mean of its feature, learnt in fit."""

    def fit(self, X, y=None):
        """Learn the mean of each state feature (for unknown values); returns self."""
        state = self._split(X)[1]
        with np.errstate(all='ignore'):
            self.state_mean_ = np.nan_to_num(np.nanmean(state, axis=0))
        self.n_features_out_ = len(FEATURE_NAMES) + len(STATE_FEATURE_NAMES)
        return self

    def transform(self, X):
        """Patch features, then the state with NaN replaced by the training mean."""
        patches, state = self._split(X)
        state = np.where(np.isfinite(state), state, self.state_mean_)
        return np.hstack((patch_features(patches), state))

    def get_feature_names_out(self, input_features=None):
        """Feature names, for sklearn's introspection."""
        return np.asarray((*FEATURE_NAMES, *STATE_FEATURE_NAMES), dtype=object)

    @staticmethod
    def _split(X) -> tuple[np.ndarray, np.ndarray]:
        rows = np.asarray(X, dtype=np.float64)
        width = PATCH_SIZE_PX * PATCH_SIZE_PX + len(STATE_FEATURE_NAMES)
        if rows.ndim != 2 or rows.shape[1] != width:
            raise ModelFileError(
                f'this svr reads the patch and the robot state ({width} values a row), got '
                f'an array of shape {rows.shape}; give it the state (svr_rows)'
            )
        patches = rows[:, : PATCH_SIZE_PX * PATCH_SIZE_PX].reshape(
            -1, PATCH_SIZE_PX, PATCH_SIZE_PX
        )
        return patches, rows[:, PATCH_SIZE_PX * PATCH_SIZE_PX :]


def svr_rows(patches_m: np.ndarray, state: np.ndarray | None) -> np.ndarray:
    """What an SVR pipeline reads: the patches alone, or [flattened patch, state] rows."""
    if state is None:
        return patches_m
    patches = np.asarray(patches_m, dtype=np.float64)
    return np.hstack((patches.reshape(len(patches), -1), np.asarray(state, dtype=np.float64)))


def make_svr_pipeline(config: SvrConfig = SvrConfig(), inputs: str = INPUTS_PATCH) -> Pipeline:
    """The unfitted features -> scaler -> SVR pipeline (state features after the patch's)."""
    features = PatchFeatures() if check_inputs(inputs) == INPUTS_PATCH else PatchStateFeatures()
    return Pipeline(
        [
            ('features', features),
            ('scaler', StandardScaler()),
            (
                'svr',
                SVR(
                    kernel=config.kernel,
                    C=config.C,
                    epsilon=config.epsilon,
                    gamma=config.gamma,
                    cache_size=config.cache_size_mb,
                ),
            ),
        ]
    )


def fit_svr(
    patches_m: np.ndarray,
    slip_m: np.ndarray,
    groups: np.ndarray | None = None,
    config: SvrConfig = SvrConfig(),
    state: np.ndarray | None = None,
) -> tuple[Pipeline, dict | None]:
    """Fit the pipeline; with config.grid_search, pick C/epsilon/gamma by GroupKFold on runs.

    With `state` (N, 18) the pipeline reads the robot state too (inputs 'patch+state').
    Returns the fitted pipeline and the grid report (None without grid search).
    """
    pipeline = make_svr_pipeline(config, INPUTS_PATCH if state is None else INPUTS_STATE)
    patches_m = svr_rows(patches_m, state)
    if not config.grid_search:
        return pipeline.fit(patches_m, slip_m), None
    search = GridSearchCV(
        pipeline,
        {k: list(v) for k, v in config.grid.items()},
        cv=GroupKFold(n_splits=config.grid_folds),
        scoring='neg_root_mean_squared_error',
        refit=True,
        n_jobs=1,
    )
    search.fit(patches_m, slip_m, groups=groups)
    results = search.cv_results_
    rows = [
        {
            'params': {k: _plain(v) for k, v in params.items()},
            'rmse_mean_m': float(-mean),
            'rmse_std_m': float(std),
        }
        for params, mean, std in zip(
            results['params'], results['mean_test_score'], results['std_test_score']
        )
    ]
    report = {
        'grid': {k: [_plain(x) for x in v] for k, v in config.grid.items()},
        'folds': config.grid_folds,
        'cv': 'GroupKFold by run_id',
        'best_params': {k: _plain(v) for k, v in search.best_params_.items()},
        'best_rmse_m': float(-search.best_score_),
        'results': sorted(rows, key=lambda r: r['rmse_mean_m']),
    }
    return search.best_estimator_, report


def _plain(value):
    """Numpy scalars to Python ones, for JSON."""
    return value.item() if isinstance(value, np.generic) else value


def n_support_vectors(pipeline: Pipeline) -> int:
    """Number of support vectors: the cost of one prediction is proportional to it."""
    return int(pipeline.named_steps['svr'].support_vectors_.shape[0])


def predict_from_features(
    pipeline: Pipeline, features: np.ndarray, progress=None, dtype: torch.dtype = torch.float64
) -> np.ndarray:
    """Predict from precomputed (M, 5) features in cache-sized blocks with one matmul each.

    Evaluates exactly sklearn's decision function, sum_i a_i exp(-g |x - sv_i|^2) + b, on
    torch (libsvm's predict is single-threaded). The exponent 2g x.s - g|s|^2 - g|x|^2 is one
    matrix product of augmented rows [x, |x|^2, 1] and [2g s, -g, -g|s|^2], so a block needs
    only three passes (matmul, exp, mat-vec) while it is in cache. Rows with NaN features give
    NaN. float64 matches sklearn to ~1e-13 m; float32 is off by up to ~3e-5 m (summing
    thousands of terms), so it is not the default.
    """
    scaled = pipeline.named_steps['scaler'].transform(np.asarray(features, dtype=np.float64))
    svr = pipeline.named_steps['svr']
    out = np.full(scaled.shape[0], np.nan)
    finite = np.flatnonzero(np.isfinite(scaled).all(axis=1))
    if svr.kernel != 'rbf':
        out[finite] = svr.predict(scaled[finite])
        return out
    gamma, intercept = float(svr._gamma), float(svr.intercept_[0])
    support = torch.from_numpy(np.ascontiguousarray(svr.support_vectors_, dtype=np.float64))
    support_aug = torch.cat(
        (
            2.0 * gamma * support,
            torch.full((support.shape[0], 1), -gamma, dtype=torch.float64),
            -gamma * (support * support).sum(dim=1, keepdim=True),
        ),
        dim=1,
    )
    support_aug = support_aug.T.contiguous().to(dtype)
    dual = torch.from_numpy(np.ascontiguousarray(svr.dual_coef_[0])).to(dtype)
    x = torch.from_numpy(scaled[finite])
    x_aug = torch.cat(
        (x, (x * x).sum(dim=1, keepdim=True), torch.ones((x.shape[0], 1), dtype=torch.float64)),
        dim=1,
    ).to(dtype)
    rows_per_block = max(1, PREDICT_BLOCK_ELEMENTS // support.shape[0])
    kernel_buffer = torch.empty(rows_per_block, support.shape[0], dtype=dtype)
    result = torch.empty(x.shape[0], dtype=dtype)
    reported = 0
    for start in range(0, x.shape[0], rows_per_block):
        stop = min(start + rows_per_block, x.shape[0])
        kernel = kernel_buffer[: stop - start]
        torch.mm(x_aug[start:stop], support_aug, out=kernel)
        # The exponent is <= 0 up to rounding (~1e-13): exp of it is <= 1 + 1e-13, so no
        # clamp pass (it cost ~20 % of the time).
        kernel.exp_()
        torch.mv(kernel, dual, out=result[start:stop])
        if progress is not None and (stop - reported >= PROGRESS_ROWS or stop == x.shape[0]):
            progress.update(stop - reported)
            reported = stop
    out[finite] = result.double().numpy() + intercept
    return out


def save_svr(
    directory: str | Path, pipeline: Pipeline, metadata: dict, overwrite: bool = False
) -> Path:
    """Write svr.joblib (whole pipeline incl. scaler) and the svr.json sidecar."""
    directory = Path(directory)
    with atomic_path(directory / SVR_FILE, overwrite) as tmp:
        joblib.dump(pipeline, tmp)
    sidecar = {
        **metadata,
        'model': 'svr',
        'file': SVR_FILE,
        'n_support_vectors': n_support_vectors(pipeline),
        'features': list(FEATURE_NAMES),
        'feature_definition': FEATURE_DEFINITION,
        'input': 'heightmap_raw_m (N, 20, 20) metres',
    }
    if svr_inputs(pipeline) == INPUTS_STATE:
        scaler = pipeline.named_steps['scaler']
        n = len(FEATURE_NAMES)
        sidecar.update(
            features=[*FEATURE_NAMES, *STATE_FEATURE_NAMES],
            input='[heightmap_raw_m (400 values, metres), state (18)] rows (svr.svr_rows)',
            **state_sidecar(
                INPUTS_STATE, StateScaler(scaler.mean_[n:].copy(), scaler.scale_[n:].copy())
            ),
        )
    else:
        sidecar.update(state_sidecar(INPUTS_PATCH, None))
    write_json(directory / SVR_META, sidecar, overwrite)
    return directory / SVR_FILE


def svr_inputs(pipeline: Pipeline) -> str:
    """What a fitted pipeline reads: 'patch' or 'patch+state'."""
    features = pipeline.named_steps['features']
    return INPUTS_STATE if isinstance(features, PatchStateFeatures) else INPUTS_PATCH


def load_svr(directory: str | Path) -> tuple[Pipeline, dict]:
    """Load the pipeline and its sidecar from a model directory, old layouts included."""
    path, meta = model_files(directory, 'svr', SVR_FILE, SVR_META)
    with _former_module_names():
        try:
            pipeline = joblib.load(path)
        except Exception as err:  # noqa: BLE001 - unpickling a damaged file raises anything
            raise ModelFileError(unreadable_file(path, err)) from err
    if not isinstance(pipeline, Pipeline):
        raise ModelFileError(
            f'{path} holds a {type(pipeline).__name__}, not the SVR pipeline `foothold train` '
            'writes; train it again with `foothold train --model svr`'
        )
    return pipeline, read_json(meta)


# Pickles name the module of each class: svr.joblib files written before foothold_learning
# was laid out by stage name PatchFeatures under its former module.
FORMER_MODULE_NAMES = ('foothold_learning.svr',)


@contextlib.contextmanager
def _former_module_names() -> Iterator[None]:
    """This module also under its former names while a pickle is read."""
    added = [name for name in FORMER_MODULE_NAMES if name not in sys.modules]
    for name in added:
        sys.modules[name] = sys.modules[__name__]
    try:
        yield
    finally:
        for name in added:
            sys.modules.pop(name, None)


def config_dict(config: SvrConfig) -> dict:
    """The config as JSON-friendly dict."""
    return asdict(config)
