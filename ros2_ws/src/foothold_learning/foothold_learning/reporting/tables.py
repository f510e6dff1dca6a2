"""Markdown for scorecards (scorecard.py): the regression table and the heavy-slip ranking."""

from __future__ import annotations

PREDICTOR_ORDER = ('mean', 'median', 'svr', 'cnn')
NOT_SHOWN = '-'


def fmt(value, digits: int = 5) -> str:
    """A number to fixed decimals; None/NaN as a dash."""
    if value is None or value != value:
        return NOT_SHOWN
    return f'{value:.{digits}f}'


def _ordered(names) -> list[str]:
    """Baselines first, then models in a stable order."""
    names = list(names)
    known = [n for n in PREDICTOR_ORDER if n in names]
    return known + sorted(n for n in names if n not in known)


def set_heading(card: dict) -> str:
    """'n = .. footholds, .. heavy slips > .. m, base rate ..'."""
    return (
        f'n = {card["n"]} footholds, {card["n_heavy"]} heavy slips > '
        f'{card["boundary_m"]:g} m, base rate {fmt(card["heavy_rate"], 3)}'
    )


def scorecard_markdown(title: str, card: dict) -> list[str]:
    """Lines of one set: heading, baseline source, regression table, ranking table."""
    base = card['baseline']
    lines = [
        f'### {title} ({set_heading(card)})',
        '',
        f'Baselines: constant mean {base["mean_m"]:.5f} m and median '
        f'{base["median_m"]:.5f} m of the {base["train_set"]} (n = {base["n_train"]}).',
        '',
    ]
    small = card['warning'] is not None
    if small:
        lines += [
            f'> **Warning**: {card["warning"]}; ratios are not shown and the ranking is '
            'indicative only.',
            '',
        ]
    lines += [
        '| predictor | RMSE [m] | MAE [m] | RMSE / mean-predictor RMSE |',
        '|---|---|---|---|',
    ]
    for name in _ordered(card['regression']):
        m = card['regression'][name]
        label = f'{name} of {base["train_set"]}' if name in ('mean', 'median') else name
        ratio = NOT_SHOWN if small else fmt(m['rmse_ratio_to_mean'], 3)
        lines.append(f'| {label} | {fmt(m["rmse_m"])} | {fmt(m["mae_m"])} | {ratio} |')
    lines.append('')
    if 'ranking' in card:
        tail = round(100 * card['tail_fraction'])
        rate = fmt(card['heavy_rate'], 3)
        caveat = f' **Indicative only: {card["n_heavy"]} heavy slips.**' if small else ''
        lines += [
            f'Heavy-slip ranking (label > {card["boundary_m"]:g} m). No skill: ROC-AUC '
            f'0.5, average precision = base rate {rate}, both tails = base rate.{caveat}',
            '',
            f'| predictor | ROC-AUC | average precision (base rate {rate}) | '
            f'heavy-slip rate, safest {tail} % | heavy-slip rate, riskiest {tail} % |',
            '|---|---|---|---|---|',
        ]
        for name in _ordered(card['ranking']):
            r = card['ranking'][name]
            lines.append(
                f'| {name} | {fmt(r["roc_auc"], 3)} | '
                f'{fmt(r["average_precision"], 3)} | '
                f'{fmt(r["heavy_rate_safest"], 3)} | '
                f'{fmt(r["heavy_rate_riskiest"], 3)} |'
            )
        lines.append('')
    return lines


def failure_scorecard_markdown(title: str, card: dict) -> list[str]:
    """Lines of one set of the outcome label: heading, failure ranking, calibration."""
    rate = fmt(card['heavy_rate'], 3)
    lines = [
        f'### {title} (n = {card["n"]} footholds, {card["n_heavy"]} failures, base rate {rate})',
        '',
    ]
    if card['warning'] is not None:
        lines += [f'> **Warning**: {card["warning"].replace("heavy slips", "failures")}.', '']
    if 'ranking' in card:
        tail = round(100 * card['tail_fraction'])
        lines += [
            f'Failure ranking. No skill: ROC-AUC 0.5, average precision = base rate {rate}.',
            '',
            f'| predictor | ROC-AUC | average precision (base rate {rate}) | '
            f'failure rate, safest {tail} % | failure rate, riskiest {tail} % |',
            '|---|---|---|---|---|',
        ]
        for name in _ordered(card['ranking']):
            r = card['ranking'][name]
            lines.append(
                f'| {name} | {fmt(r["roc_auc"], 3)} | {fmt(r["average_precision"], 3)} | '
                f'{fmt(r["heavy_rate_safest"], 3)} | {fmt(r["heavy_rate_riskiest"], 3)} |'
            )
        lines.append('')
    return lines + _calibration_markdown(card)


def _calibration_markdown(card: dict) -> list[str]:
    """Brier score, ECE and the reliability bins of every predictor of P(failure)."""
    base = card['baseline']
    lines = [
        f'Calibration of P(failure) (constant: the failure rate {base["mean_m"]:.4f} of the '
        f'{base["train_set"]}). Lower Brier and ECE are better.',
        '',
        '| predictor | Brier | ECE |',
        '|---|---|---|',
    ]
    for name in _ordered(card['calibration']):
        c = card['calibration'][name]
        label = f'constant rate of {base["train_set"]}' if name == 'mean' else name
        lines.append(f'| {label} | {fmt(c["brier"], 4)} | {fmt(c["ece"], 4)} |')
    models = [n for n in _ordered(card['calibration']) if n != 'mean']
    lines += [
        '',
        'Reliability (predicted probability bin: n, mean prediction / observed failure rate)',
        '',
        '| bin | ' + ' | '.join(models) + ' |',
        '|---|' + '---|' * len(models),
    ]
    for k, first in enumerate(card['calibration'][models[0]]['reliability'] if models else []):
        cells = []
        for name in models:
            b = card['calibration'][name]['reliability'][k]
            cells.append(
                f'{b["n"]}: {fmt(b["mean_p"], 3)} / {fmt(b["rate"], 3)}' if b['n'] else '-'
            )
        lines.append(f'| {first["low"]:.1f}-{first["high"]:.1f} | ' + ' | '.join(cells) + ' |')
    lines.append('')
    return lines
