"""Markdown of a leave-one-terrain-out result (crossval.py): per fold, mean +- std, tests."""

from __future__ import annotations

from foothold_learning.dataset.reader import TARGET_COLUMNS
from foothold_learning.evaluation.paired import format_ci
from foothold_learning.reporting.tables import NOT_SHOWN, fmt

METRIC_TITLES = {
    'rmse_m': 'RMSE [m]',
    'roc_auc': 'ROC-AUC',
    'average_precision': 'average precision',
}
SET_TITLES = {
    'test_natural': 'held-out terrain, natural',
    'test_balanced': 'held-out terrain, rebalanced',
}


def _row(cells) -> str:
    return '| ' + ' | '.join(str(c) for c in cells) + ' |'


def _per_fold(result: dict, set_key: str, metric: str, models: list[str]) -> list[str]:
    """One row per held-out terrain: size, then the metric per predictor."""
    digits = 5 if metric == 'rmse_m' else 3
    lines = [
        f'### Per fold: {SET_TITLES[set_key]}, {METRIC_TITLES[metric]}',
        '',
        _row(['held-out terrain', 'n', 'heavy', 'base rate', *models, 'note']),
        _row(['---'] * (len(models) + 5)),
    ]
    for fold in result['folds']:
        card = fold['sets'].get(set_key)
        if card is None:
            lines.append(
                _row([fold['terrain'], 0, 0, NOT_SHOWN, *[NOT_SHOWN] * len(models), 'empty'])
            )
            continue
        group = card['ranking'] if 'ranking' in card and metric != 'rmse_m' else card['regression']
        values = [fmt(group.get(m, {}).get(metric), digits) for m in models]
        note = 'too small: left out of means and tests' if card['warning'] else ''
        lines.append(
            _row(
                [
                    fold['terrain'],
                    card['n'],
                    card['n_heavy'],
                    fmt(card['heavy_rate'], 3),
                    *values,
                    note,
                ]
            )
        )
    return lines + ['']


def _summary(result: dict, columns: list[str]) -> list[str]:
    """Mean +- std over the usable folds, one row per (set, metric)."""
    lines = [
        '### Mean +- std over folds (folds too small to say anything left out)',
        '',
        _row(['set', 'metric', *columns]),
        _row(['---'] * (len(columns) + 2)),
    ]
    keys = dict.fromkeys(k.rsplit('.', 1)[0] for k in result['summary'])
    for key in keys:
        set_key, metric = key.split('.')
        digits = 5 if metric == 'rmse_m' else 3
        cells = []
        for model in columns:
            s = result['summary'].get(f'{key}.{model}')
            cells.append(
                NOT_SHOWN
                if s is None or s['mean'] is None
                else f'{fmt(s["mean"], digits)} +- {fmt(s["std"], digits)} ({s["n_folds"]})'
            )
        lines.append(_row([SET_TITLES[set_key], METRIC_TITLES[metric], *cells]))
    return lines + ['', '(n) = folds used.', '']


def _comparisons(result: dict) -> list[str]:
    """Paired tests: table, then one sentence each, primary first."""
    comparisons = sorted(result['comparisons'], key=lambda c: not c['primary'])
    if not comparisons:
        return ['No paired comparison: no fold is big enough to say anything.', '']
    lines = [
        '### Paired comparisons across folds',
        '',
        'A model is called better only when the two-sided sign test over folds gives '
        'p < alpha and the paired bootstrap CI of the mean difference excludes 0. The '
        'primary comparison is each CNN against the SVR on the natural held-out RMSE; '
        f'the other {len(comparisons) - sum(c["primary"] for c in comparisons)} are '
        'secondary, without multiple-comparison correction.',
        '',
        _row(
            [
                'a',
                'b',
                'set, metric',
                'folds a better / b better / ties',
                'sign test p',
                'mean a - b',
                'CI',
                'primary',
            ]
        ),
        _row(['---'] * 8),
    ]
    for c in comparisons:
        ci = format_ci(c)
        lines.append(
            _row(
                [
                    c['a'],
                    c['b'],
                    c['metric'],
                    f'{c["wins_a"]} / {c["wins_b"]} / {c["ties"]}',
                    f'{c["sign_test_p"]:.3g}',
                    f'{c["mean_difference"]:.4g}',
                    ci,
                    'yes' if c['primary'] else '',
                ]
            )
        )
    lines += ['', 'Primary comparisons:', '']
    lines += [f'- {c["verdict"]}' for c in comparisons if c['primary']]
    return lines + ['', 'Every comparison with its sentence: `comparisons` in crossval.json.', '']


def _label(result: dict) -> str:
    """Which slip label the folds learnt and were scored on (--target)."""
    target = result['dataset'].get('target')
    return f'`--target {target}` ({TARGET_COLUMNS[target]})' if target else 'not recorded'


def crossval_markdown(result: dict) -> str:
    """The whole crossval.md page."""
    cfg, models = result['config'], result['models']
    train = cfg['cnn_train']
    variants = '; '.join(
        f'cnn_{v}: padding {a["padding"]}, batch norm {a["batch_norm"]}'
        for v, a in cfg['cnn_architectures'].items()
    )
    lines = [
        '## Leave-one-terrain-out cross-validation',
        '',
        f'Dataset `{result["dataset"]["path"]}` (sha256 '
        f'{result["dataset"]["sha256"][:12]}), label {_label(result)}, '
        f'{len(result["folds"])} folds, one per '
        'terrain; inside each fold the other terrains are split by run into training '
        f'and validation (split seed {cfg["split"]["seed"]}, heavy slip > '
        f'{cfg["split"]["boundary_m"]:g} m). Models trained per fold: {", ".join(models)}'
        f' ({variants}); CNN up to {train["epochs"]} epochs, early stopping after '
        f'{train["patience_epochs"]} without validation improvement, seed '
        f"{train['seed']}. Constant baselines per fold: mean and median of that fold's "
        'training set of the same kind.',
        '',
    ]
    lines += _per_fold(result, 'test_natural', 'rmse_m', ['mean', 'median', *models])
    lines += _per_fold(result, 'test_natural', 'roc_auc', models)
    lines += _per_fold(result, 'test_natural', 'average_precision', models)
    lines += _per_fold(result, 'test_balanced', 'rmse_m', ['mean', 'median', *models])
    lines += _summary(result, ['mean', 'median', *models])
    lines += _comparisons(result)
    return '\n'.join(lines)
