"""Paired tests of walk-eval: each guided arm against nominal, and the learned arms against
the heuristic, over the same trials.

A pair is one trial (terrain, run index) walked by both arms. Per trial and metric the
guided value minus the nominal one is a difference; `foothold_learning.evaluation.paired` turns the
differences into wins/losses, a two-sided sign test and a paired bootstrap 95 % interval of
the mean difference (trials resampled with their pairs). On a yes/no outcome (crossed, fell)
the sign test over pairs is the exact McNemar test: only discordant pairs count. Each
comparison also carries the smallest effect its sample can detect (`walk_eval_power`). A trial
without a value in either arm (no foothold, so no slip rate) is left out of that metric.
"""

from __future__ import annotations

import math

import numpy as np

from foothold_learning.closed_loop.walk_eval_power import (
    smallest_detectable_difference,
    smallest_detectable_share,
)
from foothold_learning.closed_loop.walk_eval_stats import PER_100
from foothold_learning.evaluation.paired import format_ci, paired_comparison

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
    ('crossed', 'crossed', False, lambda r: float(r.crossed)),
    ('falls', 'falls', True, lambda r: float(r.fell)),
    ('distance_m', 'distance [m]', False, lambda r: r.distance_m),
)
# Yes/no outcomes per trial: their paired test is the exact McNemar test.
BINARY_METRICS = frozenset({'crossed', 'falls'})
MCNEMAR = 'McNemar (exact)'
SIGN_TEST = 'sign test'
CLAIM_SEPARATOR = ' is better than '
HEURISTIC_ARM = 'heuristic'
LEARNED_ARMS = ('svr', 'cnn')


def _by_trial(results: list, level: str, arm: str) -> dict[tuple[str, int], object]:
    return {
        (r.spec.terrain_id, r.spec.run_index): r
        for r in results
        if r.spec.level == level and r.arm == arm
    }


def paired_table(
    results: list, seed: int = 0, baseline: str = BASELINE_ARM, arms: list[str] | None = None
) -> dict[str, dict[str, dict[str, dict]]]:
    """{level: {arm: {metric: paired comparison arm vs baseline}}}.

    Each comparison is `paired.paired_comparison(arm, baseline)` (its `n_folds` counts
    trials) plus `claim`: the better arm's name when the sign test and the interval agree,
    else None. `arms` default: every arm but the baseline.
    """
    table: dict[str, dict[str, dict[str, dict]]] = {}
    if arms is None:
        arms = [a for a in dict.fromkeys(r.arm for r in results) if a != baseline]
    for level in sorted({r.spec.level for r in results}):
        nominal = _by_trial(results, level, baseline)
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
                    a[both], b[both], (arm, baseline), label, lower_is_better, seed=seed
                )
                binary = metric in BINARY_METRICS
                c['test'] = MCNEMAR if binary else SIGN_TEST
                c['smallest_detectable_effect'] = (
                    smallest_detectable_share(int(both.sum()))
                    if binary
                    else smallest_detectable_difference(a[both] - b[both])
                )
                claimed = CLAIM_SEPARATOR in c['verdict']
                c['claim'] = c['verdict'].split(CLAIM_SEPARATOR)[0] if claimed else None
                table.setdefault(level, {}).setdefault(arm, {})[metric] = c
    return table


def _number(value: float, digits: int = 3) -> str:
    return '-' if value is None or value != value else f'{value:.{digits}g}'


def learned_vs_heuristic(results: list, seed: int = 0) -> dict:
    """The learned arms (svr, cnn) paired against the heuristic ({} without one of them)."""
    arms = list(dict.fromkeys(r.arm for r in results))
    learned = [a for a in LEARNED_ARMS if a in arms]
    if HEURISTIC_ARM not in arms or not learned:
        return {}
    return paired_table(results, seed, HEURISTIC_ARM, learned)


def paired_markdown(table: dict, baseline: str = BASELINE_ARM) -> str:
    """One row per level, arm and metric: arm - baseline over paired trials, the test, and
    the smallest effect the pairs can detect (alpha 0.05; 80 % power for numbers)."""
    lines = [
        f'| level | arm vs {baseline} | metric | pairs | arm better / worse / tie | '
        f'test | p | mean difference (arm - {baseline}) [95 % CI] | '
        'smallest detectable effect | claim |',
        '|' + '---|' * 10,
    ]
    for level, arms in table.items():
        for arm, metrics in arms.items():
            for c in metrics.values():
                lines.append(
                    f'| {level} | {arm} | {c["metric"]} | {c["n_folds"]} | '
                    f'{c["wins_a"]} / {c["wins_b"]} / {c["ties"]} | '
                    f'{c.get("test", SIGN_TEST)} | {_number(c["sign_test_p"])} | '
                    f'{_number(c["mean_difference"])} {format_ci(c)} | '
                    f'{_number(c.get("smallest_detectable_effect"))} | {c["claim"] or "none"} |'
                )
    return '\n'.join(lines) + '\n'


def results_from_json(payload: dict) -> list:
    """The TrialResults of a walk_eval.json payload (its `trials`)."""
    from foothold_learning.closed_loop.walk_eval import TrialResult, TrialSpec

    fields = set(TrialResult.__dataclass_fields__)
    return [
        TrialResult(
            **{
                **{k: v for k, v in t.items() if k in fields},
                'spec': TrialSpec(**t['spec']),
            }
        )
        for t in payload['trials']
    ]


def main(argv: list[str] | None = None) -> int:
    """`python -m foothold_learning.closed_loop.walk_eval_paired DIR`: the paired tables of an
    existing walk-eval folder (e.g. one written before the learned-vs-heuristic table existed)."""
    import sys

    from foothold_learning.artifacts import read_json

    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        usage = 'usage: python -m foothold_learning.closed_loop.walk_eval_paired WALK_EVAL_DIR'
        print(usage, file=sys.stderr)
        return 2
    payload = read_json(f'{args[0]}/walk_eval.json')
    results, seed = results_from_json(payload), int(payload['meta'].get('seed', 0))
    print(paired_markdown(paired_table(results, seed)))
    against = learned_vs_heuristic(results, seed)
    if against:
        print(paired_markdown(against, HEURISTIC_ARM))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
