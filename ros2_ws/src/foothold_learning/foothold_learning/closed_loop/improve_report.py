"""The feedback loop's curve: held-out crossing share and heavy slips per 100 footholds per
round, for each arm, with their 95 % intervals (Wilson, walk_eval_stats)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

CURVE_FILE = 'improve_curve.png'
TABLE_FILE = 'improve.md'
METRICS = (
    ('crossing_share', 'held-out crossing share'),
    ('heavy_slips_per_100', 'heavy slips per 100 footholds'),
)


def pooled(rounds: list[dict], arm: str, key: str) -> tuple[np.ndarray, np.ndarray]:
    """Per round: the arm's value over all levels and its 95 % interval (Wilson on counts)."""
    from foothold_learning.closed_loop.walk_eval_stats import PER_100, wilson_interval

    values, cis = [], []
    for r in rounds:
        cells = [level[arm] for level in r['heldout'].values() if arm in level]
        if key == 'crossing_share':
            n = sum(c['runs'] for c in cells)
            k = sum(round(c['crossing_share'] * c['runs']) for c in cells)
            scale = 1.0
        else:
            n = sum(c['footholds'] for c in cells)
            k = sum(round(c['heavy_slips_per_100'] * c['footholds'] / PER_100) for c in cells)
            scale = PER_100
        values.append(scale * k / n if n else math.nan)
        cis.append([scale * v for v in wilson_interval(k, n)])
    return np.array(values), np.array(cis).reshape(-1, 2)


def arms_of(rounds: list[dict]) -> list[str]:
    """Arms in the order they were walked."""
    return list(dict.fromkeys(a for r in rounds for level in r['heldout'].values() for a in level))


def markdown(rounds: list[dict]) -> str:
    """One row per round and arm."""
    lines = [
        '| round | collected with | recordings | dataset rows | arm | held-out crossing '
        '[95 % CI] | heavy slips / 100 [95 % CI] |',
        '|' + '---|' * 7,
    ]
    for arm in arms_of(rounds):
        cross, cross_ci = pooled(rounds, arm, 'crossing_share')
        heavy, heavy_ci = pooled(rounds, arm, 'heavy_slips_per_100')
        for k, r in enumerate(rounds):
            lines.append(
                f'| {r["round"]} | {r["collect_arm"]} | {r["recordings"]} | '
                f'{r["dataset_rows"]} | {arm} | {cross[k]:.2f} [{cross_ci[k, 0]:.2f}, '
                f'{cross_ci[k, 1]:.2f}] | {heavy[k]:.2f} [{heavy_ci[k, 0]:.2f}, '
                f'{heavy_ci[k, 1]:.2f}] |'
            )
    return '\n'.join(lines) + '\n'


def curve(rounds: list[dict], out_path: Path) -> Path:
    """Two panels, one line per arm, intervals as error bars."""
    import matplotlib

    matplotlib.use('Agg')
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 3.6), dpi=100)
    x = np.array([r['round'] for r in rounds])
    for i, (key, label) in enumerate(METRICS):
        ax = fig.add_subplot(1, 2, i + 1)
        for j, arm in enumerate(arms_of(rounds)):
            values, ci = pooled(rounds, arm, key)
            err = np.abs(np.vstack((values - ci[:, 0], ci[:, 1] - values)))
            ax.errorbar(x + 0.05 * j, values, yerr=np.nan_to_num(err), marker='o', capsize=3,
                        label=arm)  # fmt: skip
        ax.set_xlabel('round')
        ax.set_ylabel(label)
        ax.set_xticks(x)
        ax.legend(fontsize=8)
    fig.suptitle('foothold improve: held-out terrains, every round the same trials')
    fig.tight_layout()
    fig.savefig(out_path)
    return out_path


def write_report(rounds: list[dict], out_dir: Path) -> list[Path]:
    """improve.md and improve_curve.png in out_dir."""
    table = out_dir / TABLE_FILE
    table.write_text(markdown(rounds))
    return [table, curve(rounds, out_dir / CURVE_FILE)]
