"""The `train`, `evaluate`, `scoremap` and `report` subcommands of the `foothold` CLI.

The project CLI calls register(subparsers) and then `args.func(args)`; main() runs them alone.
Every handler returns a process exit code; library errors become one line on stderr.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import sys
from collections.abc import Sequence
from pathlib import Path

from foothold_learning import cli_values as values
from foothold_learning.dataset.reader import FILTER_NAMES, TARGET_FAILURE, TARGETS
from foothold_learning.errors import FootholdLearningError
from foothold_learning.evaluation.evaluation_configs import (
    ARMS,
    CrossValConfig,
    EvaluationConfig,
)
from foothold_learning.maps.map_configs import SLOW_REGION_PX, ZoomWindow
from foothold_learning.models.model_configs import (
    CNN_VARIANTS,
    PADDINGS,
    TORCH_THREADS,
    CnnTrainConfig,
    SvrConfig,
)
from foothold_learning.models.model_inputs import INPUTS, INPUTS_PATCH, INPUTS_STATE, dataset_state
from foothold_learning.models.splits import SplitConfig
from foothold_learning.runtime import prepare_environment

EXIT_OK, EXIT_ERROR = 0, 2
# Defaults live in the config dataclasses (model_configs.py, splits.py, evaluation_configs.py,
# map_configs.py: torch-free so `foothold --help` stays quick); options left None take them,
# the help text shows them.
SPLIT_DEFAULTS, SVR_DEFAULTS, CNN_TRAIN_DEFAULTS = SplitConfig(), SvrConfig(), CnnTrainConfig()
EVALUATION_DEFAULTS, CROSS_VALIDATION_DEFAULTS = EvaluationConfig(), CrossValConfig()
ZOOM_DEFAULTS = ZoomWindow()
# Options of `evaluate` that belong to one mode only (defaults None/False: "not given").
CROSS_VALIDATION_OPTIONS = (
    'cnn_variant',
    'arms',
    'bootstrap',
    'epochs',
    'patience',
    'batch_size',
    'learning_rate',
    'filters',
    'boundary_m',
    'no_rebalance',
    'val_fraction',
    'svr_c',
    'svr_epsilon',
)
CURVE_OPTIONS = ('no_learning_curve', 'curve_fractions', 'curve_seeds')
prepare_environment()  # torch is imported lazily by the handlers, after this


def _guarded(name: str, handler, args: argparse.Namespace) -> int:
    """Run a handler; a FootholdLearningError becomes one line on stderr and exit code 2."""
    try:
        return handler(args)
    except FootholdLearningError as err:
        print(f'foothold {name}: error: {" ".join(str(err).split())}', file=sys.stderr)
        return EXIT_ERROR


def _given(config, **values):
    """The config with the options the user gave (not None) replacing its defaults."""
    from dataclasses import replace

    return replace(config, **{k: v for k, v in values.items() if v is not None})


def _split_config(args: argparse.Namespace, holdout_terrain: str | None = None):
    """The SplitConfig the training options ask for."""
    return _given(
        SplitConfig(
            filters=None if args.filters is None else tuple(args.filters),
            holdout_terrain=holdout_terrain,
            rebalance=not args.no_rebalance,
            seed=args.seed,
        ),
        val_fraction=args.val_fraction,
        boundary_m=args.boundary_m,
        test_fraction=getattr(args, 'test_fraction', None),
    )


def _cnn_train_config(args: argparse.Namespace):
    """The CnnTrainConfig the training options ask for."""
    return _given(
        CnnTrainConfig(),
        epochs=args.epochs,
        batch_size=args.batch_size,
        learning_rate=args.learning_rate,
        patience_epochs=args.patience,
        seed=args.seed,
        direction_weight=getattr(args, 'slip_direction_weight', None),
    )


def _svr_config(args: argparse.Namespace):
    """The SvrConfig the training options ask for."""
    return _given(
        SvrConfig(),
        C=args.svr_c,
        epsilon=args.svr_epsilon,
        grid_search=getattr(args, 'grid_search', False),
    )


def _train(args: argparse.Namespace) -> int:
    """Train the requested model(s) into --out."""
    from dataclasses import replace

    from foothold_learning.dataset.reader import load_dataset
    from foothold_learning.models.model_configs import cnn_variant
    from foothold_learning.models.train_command import train

    split = _split_config(args, args.holdout_terrain)
    cnn = cnn_variant(args.cnn_variant)
    if args.padding is not None:
        cnn = replace(cnn, padding=args.padding)
    if args.batch_norm:
        cnn = replace(cnn, batch_norm=True)
    dataset = load_dataset(args.dataset, args.target)
    if args.inputs == INPUTS_STATE:
        dataset_state(dataset)  # a dataset without the state: one line, before any training
    models = ('svr', 'cnn') if args.model == 'both' else (args.model,)
    for model in models:
        meta = train(
            args.dataset,
            model,
            args.out,
            split,
            _svr_config(args),
            cnn,
            _cnn_train_config(args),
            overwrite=args.overwrite,
            progress=not args.quiet,
            dataset=dataset,
            inputs=args.inputs,
        )
        val = meta['metrics']['val_balanced']
        if dataset.target == TARGET_FAILURE:
            natural = meta['metrics']['val_natural']
            print(
                f'{model}: validation (natural) Brier {natural["brier"]:.4f} (training rate '
                f'{natural["rate_brier"]:.4f}), log loss {natural["log_loss"]:.4f}, '
                f'n={natural["n"]} -> {Path(args.out) / meta["file"]}'
            )
            continue
        print(
            f'{model}: validation RMSE {val["rmse_m"]:.5f} m (mean predictor '
            f'{val["mean_rmse_m"]:.5f} m, n={val["n"]}) -> {Path(args.out) / meta["file"]}'
        )
    return EXIT_OK


def _cross_validate(args: argparse.Namespace) -> int:
    """Leave-one-terrain-out: train per fold, write crossval.json/.md, print the tables."""
    if args.target == TARGET_FAILURE:
        raise FootholdLearningError(
            '--cross-validate trains the slip regressors; for --target failure train the '
            'classifiers with `foothold train --target failure` and evaluate them with --models'
        )
    from foothold_learning.evaluation.crossval import cross_validate_terrain
    from foothold_learning.reporting.crossval_tables import crossval_markdown

    config = _given(
        CrossValConfig(
            split=_split_config(args),
            svr=_svr_config(args),
            cnn_train=_cnn_train_config(args),
            seed=args.seed,
        ),
        n_bootstrap=args.bootstrap,
        cnn_variants=args.cnn_variant and tuple(args.cnn_variant),
        arms=args.arms and tuple(args.arms),
    )
    from foothold_learning.dataset.reader import load_dataset

    result = cross_validate_terrain(
        args.dataset,
        args.out,
        config,
        progress=not args.quiet,
        overwrite=args.overwrite,
        dataset=load_dataset(args.dataset, args.target),
    )
    print(crossval_markdown(result))
    print('wrote ' + ', '.join(str(Path(args.out) / f) for f in result['files']))
    return EXIT_OK


def _options_given(args: argparse.Namespace, names: tuple[str, ...]) -> list[str]:
    """The options among `names` the user set (their defaults are None or False)."""
    return [
        '--' + n.replace('_', '-')
        for n in names
        if getattr(args, n) is not None and getattr(args, n) is not False
    ]


def _evaluate(args: argparse.Namespace) -> int:
    """Write the chapter 5 table, scatter plots and learning curve (or cross-validate)."""
    if args.cross_validate is not None:
        if args.models is not None:
            raise FootholdLearningError(
                '--cross-validate trains its own models per fold; drop --models (the '
                'training options such as --epochs and --cnn-variant set what it trains)'
            )
        ignored = _options_given(args, CURVE_OPTIONS)
        if ignored:
            raise FootholdLearningError(
                f'{", ".join(ignored)} set the learning curve of '
                '--models; --cross-validate does not draw one'
            )
        return _cross_validate(args)
    if args.models is None:
        raise FootholdLearningError(
            'give --models DIR (from `foothold train`) or --cross-validate terrain'
        )
    ignored = _options_given(args, CROSS_VALIDATION_OPTIONS)
    if ignored:
        raise FootholdLearningError(
            f'{", ".join(ignored)} only apply with --cross-validate '
            'terrain; the models in --models are already trained'
        )
    from foothold_learning.evaluation.evaluate_command import evaluate, markdown_table

    config = _given(
        EvaluationConfig(learning_curve=not args.no_learning_curve, seed=args.seed),
        curve_fractions=args.curve_fractions and tuple(args.curve_fractions),
        curve_seeds=args.curve_seeds,
    )
    result = evaluate(
        args.dataset,
        args.models,
        args.out,
        config,
        progress=not args.quiet,
        overwrite=args.overwrite,
        target=args.target,
    )
    print(markdown_table(result['table'], result['split']))
    print('wrote ' + ', '.join(str(Path(args.out) / f) for f in result['files']))
    return EXIT_OK


def _scoremap(args: argparse.Namespace) -> int:
    """Score the terrain for every --heading and write npz/png/json per heading."""
    from foothold_learning.maps.scoremap_command import write_scoremap
    from foothold_learning.maps.terrain_scores import as_terrain

    terrain = as_terrain(args.terrain)
    for heading in args.heading:
        summary = write_scoremap(
            terrain,
            args.models,
            heading,
            args.out,
            args.slow_region,
            progress=not args.quiet,
            overwrite=args.overwrite,
            zoom=ZoomWindow(tuple(args.zoom_centre), args.zoom_size_m),
            threads=args.threads,
        )
        timing = ', '.join(f'{k} {v:.2f} s' for k, v in summary['timings_s'].items())
        print(
            f'heading {heading:g} deg: {timing} -> '
            + ', '.join(str(Path(args.out) / f) for f in summary['files'])
        )
    return EXIT_OK


def _report(args: argparse.Namespace) -> int:
    """Assemble the HTML report from a campaign directory or explicit paths."""
    from foothold_learning.reporting.report_command import REPORT_FILE, ReportInputs, write_report

    if args.campaign is not None:
        inputs = ReportInputs.from_campaign(args.campaign)
        given = {'walk_eval': args.walk_eval, 'improve': args.improve}
        inputs = dataclasses.replace(inputs, **{k: v for k, v in given.items() if v is not None})
        default_out = Path(args.campaign) / REPORT_FILE
    else:
        inputs = ReportInputs(
            args.dataset,
            args.models,
            args.evaluation,
            args.scoremaps,
            args.walk_eval,
            args.improve,
        )
        default_out = Path(REPORT_FILE)
    if all(v is None for v in vars(inputs).values()):
        raise FootholdLearningError(
            'nothing to report: give --campaign or some of '
            '--dataset/--models/--evaluation/--scoremaps/--walk-eval/--improve'
        )
    missing = [str(v) for v in vars(inputs).values() if v is not None and not Path(v).exists()]
    if missing:
        raise FootholdLearningError(
            f'{", ".join(missing)} does not exist; check the path (nothing was written)'
        )
    path = write_report(inputs, args.out or default_out)
    print(f'wrote {path}')
    return EXIT_OK


def _add_training_options(p: argparse.ArgumentParser) -> None:
    """Options shared by `train` and `evaluate --cross-validate` (what gets trained)."""
    p.add_argument(
        '--seed',
        type=int,
        default=0,
        help='split, CNN and (evaluate) learning-curve / bootstrap seed',
    )
    p.add_argument(
        '--epochs',
        type=values.AT_LEAST_ONE,
        default=None,
        help=f'CNN epochs (max; default {CNN_TRAIN_DEFAULTS.epochs})',
    )
    p.add_argument(
        '--patience',
        type=values.NON_NEGATIVE_INT,
        default=None,
        help='CNN early stopping: epochs without validation improvement '
        f'({CNN_TRAIN_DEFAULTS.patience_epochs})',
    )
    p.add_argument(
        '--batch-size',
        type=values.AT_LEAST_ONE,
        default=None,
        help=f'CNN batch ({CNN_TRAIN_DEFAULTS.batch_size})',
    )
    p.add_argument(
        '--learning-rate',
        type=values.POSITIVE,
        default=None,
        help=f'Adam ({CNN_TRAIN_DEFAULTS.learning_rate:g})',
    )
    p.add_argument(
        '--filters',
        nargs='*',
        default=None,
        metavar='NAME',
        help=f'filters to apply (default all: {" ".join(FILTER_NAMES)}); '
        'give none to keep flagged rows',
    )
    p.add_argument(
        '--boundary-m',
        type=float,
        default=None,
        help=f'little/heavy slip boundary [m] (default {SPLIT_DEFAULTS.boundary_m:g})',
    )
    p.add_argument('--no-rebalance', action='store_true')
    p.add_argument(
        '--val-fraction',
        type=values.POSITIVE_SHARE,
        default=None,
        help=f'validation share of the footholds, whole runs ({SPLIT_DEFAULTS.val_fraction:g})',
    )
    p.add_argument(
        '--svr-c', type=values.POSITIVE, default=None, help=f'SVR C (thesis {SVR_DEFAULTS.C:g})'
    )
    p.add_argument(
        '--svr-epsilon',
        type=values.NON_NEGATIVE,
        default=None,
        help=f'SVR epsilon ({SVR_DEFAULTS.epsilon:g})',
    )


def add_target_argument(parser: argparse.ArgumentParser) -> None:
    """--target: which slip label the models learn and are scored on."""
    parser.add_argument(
        '--target',
        choices=TARGETS,
        default=None,
        help='label: foot = ball-centre slip (default when the dataset has '
        'it), contact = contact-point slip, failure = the outcome label: the models become '
        'classifiers of P(failure) (docs/dataset_schema.md, docs/learning.md)',
    )


def _add_train(subparsers) -> None:
    """`foothold train`."""
    p = subparsers.add_parser('train', help='train the SVR or the CNN scorer')
    p.add_argument('dataset', type=Path, help='dataset .h5 (docs/architecture.md)')
    p.add_argument('--model', choices=('svr', 'cnn', 'both'), required=True)
    p.add_argument('--out', type=Path, required=True, help='model directory')
    p.add_argument(
        '--holdout-terrain', default=None, help='terrain id whose footholds are all the test set'
    )
    add_target_argument(p)
    _add_training_options(p)
    p.add_argument(
        '--inputs',
        choices=INPUTS,
        default=INPUTS_PATCH,
        help=f"what the model reads: '{INPUTS_PATCH}' (the thesis's height patch) or "
        f"'{INPUTS_STATE}' (also foot id, trunk roll and pitch, the other feet and the "
        'support triangles; datasets of schema 3)',
    )
    p.add_argument(
        '--slip-direction-weight',
        type=values.NON_NEGATIVE,
        default=None,
        help='CNN: > 0 adds an auxiliary output, the slip direction in the body frame, learnt '
        'on heavy slips with this loss weight (default 0: none)',
    )
    p.add_argument(
        '--cnn-variant',
        choices=sorted(CNN_VARIANTS),
        default='thesis',
        help="CNN architecture: 'thesis' (4.3.1, valid padding) or 'modern' "
        '(replicate padding + batch norm)',
    )
    p.add_argument(
        '--padding', choices=PADDINGS, default=None, help="override the variant's padding"
    )
    p.add_argument('--batch-norm', action='store_true', help='add batch norm (not thesis)')
    p.add_argument(
        '--test-fraction',
        type=values.SHARE,
        default=None,
        help=f'by-run test share without --holdout-terrain ({SPLIT_DEFAULTS.test_fraction:g})',
    )
    p.add_argument(
        '--grid-search',
        action='store_true',
        help='SVR: GridSearchCV over C/epsilon/gamma, GroupKFold by run',
    )
    p.add_argument('--overwrite', action='store_true')
    p.add_argument('--quiet', action='store_true', help='no progress bars')
    p.set_defaults(func=functools.partial(_guarded, 'train', _train))


def _add_evaluate(subparsers) -> None:
    """`foothold evaluate`."""
    p = subparsers.add_parser(
        'evaluate',
        help='RMSE and ranking tables, scatter plots, learning curve; or '
        'leave-one-terrain-out cross-validation',
    )
    p.add_argument('--dataset', type=Path, required=True)
    p.add_argument(
        '--models',
        type=values.models_path,
        default=None,
        help='model directory of `foothold train`, or reference[:patch|state|failure] (the '
        'shipped models; not with --cross-validate)',
    )
    p.add_argument('--out', type=Path, required=True)
    p.add_argument('--no-learning-curve', action='store_true')
    add_target_argument(p)
    p.add_argument(
        '--curve-fractions',
        type=values.POSITIVE_SHARE_OR_ALL,
        nargs='+',
        default=None,
        help='learning curve: fractions of the training set '
        f'({" ".join(f"{v:g}" for v in EVALUATION_DEFAULTS.curve_fractions)})',
    )
    p.add_argument(
        '--curve-seeds',
        type=values.AT_LEAST_ONE,
        default=None,
        help='learning curve: subsets and CNN seeds per point, the error bars '
        f'({EVALUATION_DEFAULTS.curve_seeds})',
    )
    p.add_argument('--overwrite', action='store_true')
    p.add_argument('--quiet', action='store_true')
    cv = p.add_argument_group(
        'cross-validation',
        'with --cross-validate terrain: every terrain held out once, '
        'SVR and CNN variant(s) trained per fold with these options',
    )
    cv.add_argument(
        '--cross-validate',
        choices=('terrain',),
        default=None,
        help='leave-one-terrain-out folds; writes crossval.{json,md}',
    )
    cv.add_argument(
        '--cnn-variant',
        nargs='+',
        choices=sorted(CNN_VARIANTS),
        default=None,
        help='CNN variants compared on the folds (default: '
        f'{" ".join(CROSS_VALIDATION_DEFAULTS.cnn_variants)})',
    )
    cv.add_argument(
        '--arms',
        nargs='+',
        choices=ARMS,
        default=None,
        help="variants of every pooled patch model, each compared with it: 'state' (the "
        "robot-state inputs, datasets of schema 3), 'per_foot' (one model per foot), "
        "'direction' (CNNs: an auxiliary slip-direction output)",
    )
    cv.add_argument(
        '--bootstrap',
        type=values.AT_LEAST_ONE,
        default=None,
        help=f'paired bootstrap resamples ({CROSS_VALIDATION_DEFAULTS.n_bootstrap})',
    )
    _add_training_options(cv)
    p.set_defaults(func=functools.partial(_guarded, 'evaluate', _evaluate))


def _add_scoremap(subparsers) -> None:
    """`foothold scoremap`."""
    p = subparsers.add_parser('scoremap', help='score every cell of a terrain')
    p.add_argument('terrain', help='terrain file (foothold_sim.terrain) or a .npy height array')
    p.add_argument(
        '--models',
        type=values.models_path,
        required=True,
        help='model directory of `foothold train`, or reference (the shipped patch models)',
    )
    p.add_argument(
        '--heading',
        type=float,
        nargs='+',
        required=True,
        help='walking direction(s) in degrees from +x towards +y',
    )
    p.add_argument('--out', type=Path, required=True)
    p.add_argument(
        '--slow-region',
        type=values.NON_NEGATIVE_INT,
        default=SLOW_REGION_PX,
        help=f'side in cells of the patch-by-patch reference region (0: skip; {SLOW_REGION_PX})',
    )
    p.add_argument(
        '--zoom-centre',
        type=float,
        nargs=2,
        default=ZOOM_DEFAULTS.centre_xy_m,
        metavar=('X', 'Y'),
        help='centre of the zoomed window in metres, terrain frame (default '
        f'{" ".join(f"{v:g}" for v in ZOOM_DEFAULTS.centre_xy_m)}: the terrain centre)',
    )
    p.add_argument(
        '--zoom-size-m',
        type=float,
        default=ZOOM_DEFAULTS.size_m,
        help=f'side of the square zoomed window in metres ({ZOOM_DEFAULTS.size_m:g})',
    )
    p.add_argument(
        '--threads',
        type=values.THREADS,
        default=TORCH_THREADS,
        help='model CPU threads (%(default)s)',
    )
    p.add_argument('--overwrite', action='store_true')
    p.add_argument('--quiet', action='store_true')
    p.set_defaults(func=functools.partial(_guarded, 'scoremap', _scoremap))


def _add_report(subparsers) -> None:
    """`foothold report`."""
    p = subparsers.add_parser('report', help='one self-contained HTML page')
    p.add_argument(
        '--campaign',
        type=Path,
        default=None,
        help='directory with dataset.h5, models/, evaluation/, scoremaps/, walk_eval/, improve/',
    )
    p.add_argument('--dataset', type=Path, default=None)
    p.add_argument('--models', type=values.models_path, default=None)
    p.add_argument('--evaluation', type=Path, default=None)
    p.add_argument('--scoremaps', type=Path, default=None)
    p.add_argument(
        '--walk-eval',
        type=Path,
        default=None,
        help='a `foothold walk-eval --out` folder (default with --campaign: '
        '<campaign>/walk_eval if it exists)',
    )
    p.add_argument(
        '--improve',
        type=Path,
        default=None,
        help='a `foothold improve --out` folder: its per-round table and curve (default with '
        '--campaign: <campaign>/improve if it exists)',
    )
    p.add_argument('--out', type=Path, default=None, help='default: <campaign>/report.html')
    p.set_defaults(func=functools.partial(_guarded, 'report', _report))


def register(subparsers) -> None:
    """Add train, evaluate, scoremap and report to an argparse subparsers object."""
    for add in (_add_train, _add_evaluate, _add_scoremap, _add_report):
        add(subparsers)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point for the learning subcommands alone."""
    parser = argparse.ArgumentParser(prog='foothold', description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest='command', required=True)
    register(subparsers)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == '__main__':
    sys.exit(main())
