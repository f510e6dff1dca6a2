"""`foothold evaluate --cross-validate terrain`: every terrain held out once.

One fold per terrain of the dataset: that terrain's footholds are the test set, the other
terrains' runs are split by run into training and validation exactly as `foothold train
--holdout-terrain` does (splits.make_splits). Per fold the SVR and every requested CNN variant
are trained from scratch (the CNN stops early on the fold's validation set) and scored on the
held-out terrain with the scorecard of `foothold evaluate` (baselines from the fold's own
training sets). Across folds: mean +- std, and paired comparisons (paired.py) of each CNN
against the SVR and of the CNN variants against each other. With `arms`, each pooled patch
model also gets its variants, each compared with it: '+state' (the robot-state inputs) and
'+per_foot' (one model per foot, on that foot's rows of the same sets) and, for the CNNs,
'+direction' (the auxiliary slip-direction output; the slip output is what is compared).
"""

from __future__ import annotations

import time
from dataclasses import asdict, replace
from itertools import combinations
from pathlib import Path

import numpy as np
from tqdm import tqdm

from foothold_learning.artifacts import atomic_path, check_writable, write_json
from foothold_learning.dataset.reader import FootholdDataset, filter_mask, load_dataset
from foothold_learning.errors import SplitError
from foothold_learning.evaluation.evaluation_configs import (
    ARM_DIRECTION,
    ARM_PER_FOOT,
    ARM_STATE,
    ARMS,
    DIRECTION_ARM_WEIGHT,
    CrossValConfig,
)
from foothold_learning.evaluation.paired import paired_comparison
from foothold_learning.evaluation.scorecard import KINDS, score_set, training_baseline
from foothold_learning.models.cnn_training import CnnRegressor
from foothold_learning.models.model_configs import cnn_variant
from foothold_learning.models.model_inputs import dataset_direction, dataset_state
from foothold_learning.models.predictors import rows_predictor
from foothold_learning.models.splits import SplitConfig, Splits, make_splits
from foothold_learning.models.svr import fit_svr
from foothold_learning.reporting.crossval_tables import crossval_markdown
from foothold_learning.reporting.figures import plot_crossval

CV_JSON, CV_MD, CV_PNG = 'crossval.json', 'crossval.md', 'crossval.png'
# (set, metric, lower is better): what the paired comparisons and the summary look at
COMPARED = (
    ('test_natural', 'rmse_m', True),
    ('test_natural', 'roc_auc', False),
    ('test_natural', 'average_precision', False),
    ('test_balanced', 'rmse_m', True),
)
PRIMARY = ('test_natural', 'rmse_m')  # the comparison each CNN vs SVR claim rests on


def base_names(config: CrossValConfig) -> list[str]:
    """The pooled patch models: 'svr' and 'cnn_<variant>' for every variant."""
    return ['svr'] + [f'cnn_{v}' for v in config.cnn_variants]


def model_names(config: CrossValConfig) -> list[str]:
    """The pooled patch models, then '<model>+<arm>' for every arm, in table order."""
    unknown = sorted(set(config.arms) - set(ARMS))
    if unknown:
        raise ValueError(f'unknown cross-validation arm(s) {unknown}; choose from {ARMS}')
    bases = base_names(config)
    return bases + [
        f'{b}+{arm}'
        for arm in config.arms
        for b in bases
        if not (arm == ARM_DIRECTION and b == 'svr')  # the SVR has one output
    ]


def _fit_one(
    dataset: FootholdDataset,
    base: str,
    train_rows: np.ndarray,
    val_rows: np.ndarray,
    state: np.ndarray | None,
    config: CrossValConfig,
    direction_weight: float = 0.0,
) -> tuple[object, dict]:
    """One model of a fold (svr or cnn_<variant>) on these rows, with the state if given
    and (a CNN) the auxiliary slip-direction output with direction_weight > 0."""
    slip, started = dataset.slip_m, time.perf_counter()
    if base == 'svr':
        model, _ = fit_svr(
            dataset.heightmap_raw_m[train_rows],
            slip[train_rows],
            dataset.run_id[train_rows],
            config.svr,
            state=None if state is None else state[train_rows],
        )
        return model, {'fit_seconds': time.perf_counter() - started}
    train = replace(config.cnn_train, direction_weight=direction_weight)
    regressor = CnnRegressor(cnn_variant(base.removeprefix('cnn_')), train, progress=False).fit(
        dataset.heightmap[train_rows],
        slip[train_rows],
        dataset.heightmap[val_rows],
        slip[val_rows],
        state=None if state is None else state[train_rows],
        val_state=None if state is None else state[val_rows],
        direction_rad=dataset_direction(dataset)[train_rows] if direction_weight > 0 else None,
    )
    return regressor, {
        'fit_seconds': time.perf_counter() - started,
        'best_epoch': regressor.best_epoch_,
        'epochs_run': regressor.n_epochs_run_,
    }


def _per_foot(
    dataset: FootholdDataset,
    base: str,
    train_rows: np.ndarray,
    val_rows: np.ndarray,
    config: CrossValConfig,
) -> tuple[object, dict]:
    """One model per foot, each on that foot's rows; predict(rows) asks each row's own."""
    if dataset.foot_id is None:
        raise SplitError(f'{dataset.path} has no foot_id column; per-foot models need it')
    feet = np.asarray(dataset.foot_id)
    predictors, notes = {}, {}
    for foot in np.unique(feet[train_rows]):
        own = lambda rows, f=foot: rows[feet[rows] == f]  # noqa: E731
        model, notes[int(foot)] = _fit_one(
            dataset, base, own(train_rows), own(val_rows), None, config
        )
        predictors[int(foot)] = rows_predictor(model, dataset)

    def predict(rows: np.ndarray) -> np.ndarray:
        out = np.full(len(rows), np.nan)
        for foot, predict_rows in predictors.items():
            mine = feet[rows] == foot
            if mine.any():
                out[mine] = predict_rows(rows[mine])
        return out

    return predict, {'per_foot': notes}


def terrain_folds(dataset: FootholdDataset, split: SplitConfig) -> list[tuple[str, Splits]]:
    """One (terrain, Splits) per terrain with filtered footholds, that terrain as test."""
    terrains = sorted(set(dataset.terrain_id[filter_mask(dataset, split.filters)]))
    if len(terrains) < 2:
        raise SplitError(
            f'cross-validation by terrain needs at least 2 terrains with '
            f'footholds; {dataset.path} has {terrains}'
        )
    return [(t, make_splits(dataset, replace(split, holdout_terrain=t))) for t in terrains]


def _fit_fold(dataset: FootholdDataset, splits: Splits, config: CrossValConfig) -> tuple:
    """Train every model of one fold; returns {name: predict(rows)} and training notes."""
    train_rows, val_rows = splits.balanced['train'], splits.balanced['val']
    training_baseline(dataset.slip_m, train_rows, 'balanced')  # a clear error if empty
    state = dataset_state(dataset) if ARM_STATE in config.arms else None
    predictors, notes = {}, {}
    for base in base_names(config):
        model, notes[base] = _fit_one(dataset, base, train_rows, val_rows, None, config)
        predictors[base] = rows_predictor(model, dataset)
        if ARM_STATE in config.arms:
            name = f'{base}+{ARM_STATE}'
            model, notes[name] = _fit_one(dataset, base, train_rows, val_rows, state, config)
            predictors[name] = rows_predictor(model, dataset)
        if ARM_PER_FOOT in config.arms:
            name = f'{base}+{ARM_PER_FOOT}'
            predictors[name], notes[name] = _per_foot(dataset, base, train_rows, val_rows, config)
        if ARM_DIRECTION in config.arms and base != 'svr':
            name = f'{base}+{ARM_DIRECTION}'
            model, notes[name] = _fit_one(
                dataset, base, train_rows, val_rows, None, config, DIRECTION_ARM_WEIGHT
            )
            predictors[name] = rows_predictor(model, dataset)
    return predictors, notes


def _score_fold(
    dataset: FootholdDataset, splits: Splits, predictors: dict, boundary_m: float
) -> dict:
    """Scorecards of the held-out terrain, natural and rebalanced."""
    cards = {}
    for kind in KINDS:
        sets = getattr(splits, kind)
        rows = sets['test']
        if rows.size == 0:
            continue
        baseline = training_baseline(dataset.slip_m, sets['train'], kind)
        predictions = {name: predict(rows) for name, predict in predictors.items()}
        cards[f'test_{kind}'] = score_set(
            predictions, dataset.slip_m[rows], baseline, boundary_m, ranking=kind == 'natural'
        )
    return cards


def fold_value(fold: dict, set_key: str, metric: str, model: str) -> float | None:
    """One number of one fold, or None if the set is absent or too small to say anything."""
    card = fold['sets'].get(set_key)
    if card is None or card['warning'] is not None:
        return None
    group = card['ranking'] if metric in ('roc_auc', 'average_precision') else card['regression']
    value = group.get(model, {}).get(metric)
    return None if value is None else float(value)


def summarise(folds: list[dict], models: list[str], config: CrossValConfig) -> dict:
    """Mean +- std over usable folds per (set, metric, model), and the paired comparisons."""
    summary, comparisons = {}, []
    for set_key, metric, lower in COMPARED:
        baselines = ['mean', 'median'] if metric == 'rmse_m' else []
        for model in baselines + models:
            values = [fold_value(f, set_key, metric, model) for f in folds]
            used = [v for v in values if v is not None]
            summary[f'{set_key}.{metric}.{model}'] = {
                'n_folds': len(used),
                'mean': float(np.mean(used)) if used else None,
                'std': float(np.std(used)) if used else None,
            }
        bases = [m for m in models if '+' not in m]
        cnns = [m for m in bases if m != 'svr']
        pairs = [(c, 'svr') for c in cnns] + [(b, a) for a, b in combinations(cnns, 2)]
        pairs += [(m, m.split('+')[0]) for m in models if '+' in m]  # variant vs pooled patch
        for a, b in pairs:
            both = [
                (
                    fold_value(f, set_key, metric, a),
                    fold_value(f, set_key, metric, b),
                    f['terrain'],
                )
                for f in folds
            ]
            both = [x for x in both if x[0] is not None and x[1] is not None]
            if not both:
                continue
            result = paired_comparison(
                [x[0] for x in both],
                [x[1] for x in both],
                (a, b),
                f'{set_key} {metric}',
                lower,
                config.n_bootstrap,
                seed=config.seed,
            )
            result['terrains'] = [x[2] for x in both]
            result['primary'] = (set_key, metric) == PRIMARY and b == 'svr'
            comparisons.append(result)
    return {'summary': summary, 'comparisons': comparisons}


def cross_validate_terrain(
    dataset_path: str | Path,
    out_dir: str | Path,
    config: CrossValConfig | None = None,
    progress: bool = True,
    overwrite: bool = False,
    dataset: FootholdDataset | None = None,
) -> dict:
    """Run every leave-one-terrain-out fold; write crossval.json and crossval.md.

    `dataset`: the already loaded file at dataset_path (e.g. with a chosen label target).
    """
    config = config or CrossValConfig()
    out_dir = Path(out_dir)
    for name in (CV_JSON, CV_MD, CV_PNG):
        check_writable(out_dir / name, overwrite)
    dataset = dataset if dataset is not None else load_dataset(dataset_path)
    folds_in = terrain_folds(dataset, config.split)
    models, folds = model_names(config), []
    bar = tqdm(folds_in, desc='terrain folds', unit='fold', disable=not progress)
    for terrain, splits in bar:
        bar.set_postfix_str(terrain)
        predictors, notes = _fit_fold(dataset, splits, config)
        folds.append(
            {
                'terrain': terrain,
                'split': splits.summary(),
                'training': notes,
                'sets': _score_fold(dataset, splits, predictors, config.split.boundary_m),
            }
        )
    result = {
        'dataset': {'path': str(dataset_path), 'sha256': dataset.sha256, 'target': dataset.target},
        'cross_validation': 'leave one terrain out',
        'config': {
            **asdict(config),
            'cnn_architectures': {v: asdict(cnn_variant(v)) for v in config.cnn_variants},
        },
        'models': models,
        'folds': folds,
        **summarise(folds, models, config),
        'files': [CV_JSON, CV_MD, CV_PNG],
    }
    plot_crossval(result, out_dir / CV_PNG)
    write_json(out_dir / CV_JSON, result, overwrite)
    with atomic_path(out_dir / CV_MD, overwrite) as tmp:
        tmp.write_text(crossval_markdown(result))
    return result
