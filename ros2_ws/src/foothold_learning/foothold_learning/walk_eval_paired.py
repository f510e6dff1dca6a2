"""Paired tests of walk-eval: each guided arm against nominal over the same trials.

A pair is one trial (terrain, run index) walked by both arms. Per trial and metric the
guided value minus the nominal one is a difference; `foothold_learning.paired` turns the
differences into wins/losses, a two-sided sign test and a paired bootstrap 95 % interval of
the mean difference (trials resampled with their pairs). A trial without a value in either
arm (no foothold, so no slip rate) is left out of that metric.
"""

from __future__ import annotations

import math

import numpy as np

from foothold_learning.paired import format_ci, paired_comparison
from foothold_learning.walk_eval_stats import PER_100

BASELINE_ARM = 'nominal'
# (key, label, lower is better, per-trial value of a TrialResult)
PAIRED_METRICS = (
    (
        'heavy_slips_per_100',
        'heavy slips / 100 footholds',
        True,
        lambda r: PER_100 * r.heavy_slips / r.footholds if r.footholds else math.nan,
    ),
    (
        'mean_slip_m',
        'mean slip [m]',
        True,
        lambda r: float(np.mean(r.slips_m)) if r.slips_m else math.nan,
    ),
    ('falls', 'falls', True, lambda r: float(r.fell)),
    ('distance_m', 'distance [m]', False, lambda r: r.distance_m),
)
CLAIM_SEPARATOR = ' is better than '


def _by_trial(results: list, level: str, arm: str) -> dict[tuple[str, int], object]:
    return {
        (r.spec.terrain_id, r.spec.run_index): r
        for r in results
        if r.spec.level == level and r.arm == arm
    }


def paired_table(results: list, seed: int = 0) -> dict[str, dict[str, dict[str, dict]]]:
    """{level: {guided arm: {metric: paired comparison guided vs nominal}}}.

    Each comparison is `paired.paired_comparison(guided, nominal)` (its `n_folds` counts
    trials) plus `claim`: the better arm's name when the sign test and the interval agree,
    else None.
    """
    table: dict[str, dict[str, dict[str, dict]]] = {}
    arms = [a for a in dict.fromkeys(r.arm for r in results) if a != BASELINE_ARM]
    for level in sorted({r.spec.level for r in results}):
        nominal = _by_trial(results, level, BASELINE_ARM)
        if not nominal:
            continue
        for arm in arms:
            guided = _by_trial(results, level, arm)
            keys = sorted(set(nominal) & set(guided))
            if not keys:
                continue
            for metric, label, lower_is_better, value in PAIRED_METRICS:
                a = np.array([value(guided[k]) for k in keys], dtype=np.float64)
                b = np.array([value(nominal[k]) for k in keys], dtype=np.float64)
                both = np.isfinite(a) & np.isfinite(b)
                c = paired_comparison(
                    a[both], b[both], (arm, BASELINE_ARM), label, lower_is_better, seed=seed
                )
                claimed = CLAIM_SEPARATOR in c['verdict']
                c['claim'] = c['verdict'].split(CLAIM_SEPARATOR)[0] if claimed else None
                table.setdefault(level, {}).setdefault(arm, {})[metric] = c
    return table


def _number(value: float, digits: int = 3) -> str:
    return '-' if value is None or value != value else f'{value:.{digits}g}'


def paired_markdown(table: dict) -> str:
    """One row per level, guided arm and metric: guided - nominal over paired trials."""
    lines = [
        '| level | arm vs nominal | metric | pairs | arm better / worse / tie | '
        'sign test p | mean difference (arm - nominal) [95 % CI] | claim |',
        '|' + '---|' * 8,
    ]
    for level, arms in table.items():
        for arm, metrics in arms.items():
            for c in metrics.values():
                lines.append(
                    f'| {level} | {arm} | {c["metric"]} | {c["n_folds"]} | '
                    f'{c["wins_a"]} / {c["wins_b"]} / {c["ties"]} | '
                    f'{_number(c["sign_test_p"])} | {_number(c["mean_difference"])} '
                    f'{format_ci(c)} | {c["claim"] or "none"} |'
                )
    return '\n'.join(lines) + '\n'
