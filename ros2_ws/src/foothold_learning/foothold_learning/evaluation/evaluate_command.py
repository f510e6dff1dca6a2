"""`foothold evaluate`: chapter 5 tables with same-kind baselines, ranking, scatter, curve."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from foothold_learning.artifacts import atomic_path, write_json
from foothold_learning.dataset.reader import FootholdDataset, load_dataset
from foothold_learning.evaluation.evaluation_configs import EvaluationConfig
from foothold_learning.evaluation.metrics import rmse
from foothold_learning.evaluation.scorecard import score_splits
from foothold_learning.models.cnn import CnnConfig
from foothold_learning.models.cnn_training import CnnRegressor, CnnTrainConfig
from foothold_learning.models.model_directory import LoadedModels, load_models, trained_target
from foothold_learning.models.model_inputs import INPUTS_STATE, dataset_state, model_inputs
from foothold_learning.models.predictors import rows_predictor
from foothold_learning.models.svr import SvrConfig, fit_svr
from foothold_learning.reporting.figures import plot_learning_curve, plot_scatter
from foothold_learning.reporting.tables import scorecard_markdown

# Thesis chapter 5, validation RMSE in metres (for the report's comparison row).
THESIS_RMSE_M = {'mean': 0.03144315885, 'svr': 0.03001497502, 'cnn': 0.02209672532}
METRICS_JSON, METRICS_MD = 'metrics.json', 'metrics.md'
CURVE_JSON, CURVE_PNG = 'learning_curve.json', 'learning_curve.png'


def svr_config_from_meta(meta: dict) -> SvrConfig:
    """The SVR config a model was trained with, grid-search winner applied, grid off."""
    values = dict(meta['config'])
    best = (meta.get('grid_search') or {}).get('best_params', {})
    values.update({k.removeprefix('svr__'): v for k, v in best.items()}, grid_search=False)
    return SvrConfig(**values)


def _predictions(models: LoadedModels, dataset: FootholdDataset, rows: np.ndarray) -> dict:
    """Predictions of every loaded model on some rows."""
    out = {}
    if models.svr is not None:
        out['svr'] = rows_predictor(models.svr, dataset)(rows)
    if models.cnn is not None:
        out['cnn'] = rows_predictor(models.cnn, dataset)(rows)
    return out


def metrics_table(models: LoadedModels, dataset: FootholdDataset, boundary_m: float) -> dict:
    """{'<set>_<kind>': scorecard} for every non-empty validation/test set (scorecard.py)."""
    return score_splits(
        lambda rows: _predictions(models, dataset, rows), dataset.slip_m, models.splits, boundary_m
    )


def _curve_point(
    models: LoadedModels,
    dataset: FootholdDataset,
    rows: np.ndarray,
    val_rows: np.ndarray,
    seed_offset: int,
) -> dict:
    """Validation RMSE of the mean, SVR and CNN retrained on `rows` with the full budget."""
    slip, target = dataset.slip_m[rows], dataset.slip_m[val_rows]
    point = {'mean': rmse(np.full(target.size, slip.mean()), target)}
    if models.svr_meta is not None:
        state = _state_of(models.svr_meta, dataset)
        pipeline, _ = fit_svr(
            dataset.heightmap_raw_m[rows],
            slip,
            config=svr_config_from_meta(models.svr_meta),
            state=None if state is None else state[rows],
        )
        point['svr'] = rmse(rows_predictor(pipeline, dataset)(val_rows), target)
    if models.cnn_meta is not None:
        train = CnnTrainConfig(**models.cnn_meta['train_config'])
        regressor = CnnRegressor(
            CnnConfig.from_dict(models.cnn_meta['architecture']),
            replace(train, seed=train.seed + seed_offset),
            progress=False,
        )
        state = _state_of(models.cnn_meta, dataset)
        regressor.fit(
            dataset.heightmap[rows],
            slip,
            dataset.heightmap[val_rows],
            target,
            state=None if state is None else state[rows],
            val_state=None if state is None else state[val_rows],
        )
        point['cnn'] = rmse(rows_predictor(regressor, dataset)(val_rows), target)
        point['cnn_epochs_run'] = regressor.n_epochs_run_
    return point


def _state_of(meta: dict, dataset: FootholdDataset) -> np.ndarray | None:
    """The dataset's state if the model of this sidecar reads it, else None."""
    return dataset_state(dataset) if model_inputs(meta) == INPUTS_STATE else None


def learning_curve(
    models: LoadedModels, dataset: FootholdDataset, config: EvaluationConfig, progress: bool = True
) -> dict:
    """Validation RMSE after retraining on nested random fractions, for several seeds.

    Every point trains the CNN with the full model's own budget (its epochs and early-stopping
    patience on the same validation set), so a flat tail is not a fixed-epoch artefact. Seed
    k draws its own nested subsets and trains the CNN with the model's seed + k; seed 0 at
    fraction 1.0 therefore repeats the full model's training.
    """
    train_all, val_rows = models.splits['balanced']['train'], models.splits['balanced']['val']
    seeds = [config.seed + k for k in range(config.curve_seeds)]
    per_seed: dict[str, list[list[float]]] = {}
    n_train = [max(2, round(f * train_all.size)) for f in config.curve_fractions]
    bar = tqdm(
        total=len(seeds) * len(n_train), desc='learning curve', unit='fit', disable=not progress
    )
    for k, seed in enumerate(seeds):
        order = np.random.default_rng(seed).permutation(train_all)
        points = []
        for n in n_train:
            rows = np.sort(order[:n])  # sorted as the model's own: fraction 1.0 = model rows
            points.append(_curve_point(models, dataset, rows, val_rows, k))
            bar.update()
        for name in points[0]:
            per_seed.setdefault(name, []).append([p[name] for p in points])
    bar.close()
    epochs_run = per_seed.pop('cnn_epochs_run', None)
    curve = {
        'fractions': list(config.curve_fractions),
        'n_train': n_train,
        'seeds': seeds,
        'set': 'validation (rebalanced)',
        'rmse_m': {},
    }
    for name, values in per_seed.items():
        values = np.asarray(values)
        curve['rmse_m'][name] = {
            'mean': values.mean(axis=0).tolist(),
            'std': values.std(axis=0).tolist(),
            'per_seed': values.tolist(),
        }
    if epochs_run is not None:
        train = models.cnn_meta['train_config']
        curve['cnn_budget'] = {
            'epochs': train['epochs'],
            'patience_epochs': train['patience_epochs'],
            'epochs_run_per_seed': epochs_run,
        }
    return curve


def set_title(set_name: str, kind: str, holdout: str | None) -> str:
    """'validation (by run), natural' or 'held-out terrain X, rebalanced'."""
    names = {
        'val': 'validation (by run)',
        'test': f'held-out terrain {holdout}' if holdout else 'test (by run)',
    }
    return f'{names[set_name]}, {"natural" if kind == "natural" else "rebalanced"}'


def thesis_rmse_text() -> str:
    """The thesis's chapter 5 RMSEs as one phrase: 'mean 0.03144 m, svr 0.03001 m, ...'."""
    return ', '.join(f'{k} {v:.5f} m' for k, v in THESIS_RMSE_M.items())


def markdown_table(table: dict, split: dict) -> str:
    """The chapter 5 table and the heavy-slip ranking as Markdown, one block per set."""
    holdout = split['config'].get('holdout_terrain')
    lines = []
    for key, card in table.items():
        set_name, kind = key.split('_')
        lines += scorecard_markdown(set_title(set_name, kind, holdout), card)
    lines += [
        f'Thesis chapter 5 (its own validation set, rebalanced mean): {thesis_rmse_text()}',
        '',
    ]
    return '\n'.join(lines)


def evaluate(
    dataset_path: str | Path,
    models_dir: str | Path,
    out_dir: str | Path,
    config: EvaluationConfig | None = None,
    progress: bool = True,
    overwrite: bool = False,
    target: str | None = None,
) -> dict:
    """Write metrics.json/.md, scatter_<set>.png and the learning curve into out_dir."""
    config = config or EvaluationConfig()
    out_dir = Path(out_dir)
    dataset = load_dataset(dataset_path, target or trained_target(models_dir))
    models = load_models(models_dir, dataset)
    split = next(iter(models.metas().values()))['split']
    boundary, holdout = split['config']['boundary_m'], split['config'].get('holdout_terrain')
    table = metrics_table(models, dataset, boundary)
    files = []
    for set_name in ('val', 'test'):
        rows = models.splits['balanced'][set_name]
        if rows.size == 0:
            continue
        target = dataset.slip_m[rows]
        panels = {k: (v, target) for k, v in _predictions(models, dataset, rows).items()}
        path = plot_scatter(
            panels,
            out_dir / f'scatter_{set_name}.png',
            set_title(set_name, 'balanced', holdout),
            boundary,
        )
        files.append(path.name)
    result = {
        'dataset': {'path': str(dataset_path), 'sha256': dataset.sha256, 'target': dataset.target},
        'models_dir': str(models_dir),
        'table': table,
        'thesis_rmse_m': THESIS_RMSE_M,
        'split': split,
    }
    if config.learning_curve:
        curve = learning_curve(models, dataset, config, progress)
        write_json(out_dir / CURVE_JSON, curve, overwrite)
        plot_learning_curve(curve, out_dir / CURVE_PNG)
        result['learning_curve'] = curve
        files += [CURVE_JSON, CURVE_PNG]
    result['files'] = files + [METRICS_JSON, METRICS_MD]
    write_json(out_dir / METRICS_JSON, result, overwrite)
    with atomic_path(out_dir / METRICS_MD, overwrite) as tmp:
        tmp.write_text(markdown_table(table, split))
    return result
