"""walk-eval's paired tests (guided arm vs nominal per trial) on a synthetic trial table."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import binomtest

from foothold_learning.closed_loop.walk_eval import TrialResult, TrialSpec, trial_seed
from foothold_learning.closed_loop.walk_eval_paired import (
    learned_vs_heuristic,
    paired_markdown,
    paired_table,
)

FOOTHOLDS = 50


def trial(arm: str, run: int, heavy: int, fell: bool, distance_m: float, level='slope 0 deg'):
    spec = TrialSpec('t.json', 'terrain_000', level, run, trial_seed(0, 0, run), -1.5, 0.0, 0.0)
    footholds = FOOTHOLDS if heavy >= 0 else 0
    slips = [0.03] * max(heavy, 0) + [0.01] * (footholds - max(heavy, 0))
    return TrialResult(
        spec,
        arm,
        'roll_pitch' if fell else 'crossed',
        60.0,
        5.0,
        distance_m,
        footholds,
        max(heavy, 0),
        slips,
    )


NOMINAL_HEAVY = [5, 5, 5, 5, 5, 5, 5]
GUIDED_HEAVY = [1, 2, 1, 6, 0, 2, -1]  # -1: a trial without footholds (no slip rate)
NOMINAL_FELL = [True, True, False, False, True, False, False]
GUIDED_FELL = [False, False, False, True, False, False, False]


def table():
    results = []
    for run in range(len(NOMINAL_HEAVY)):
        results.append(trial('nominal', run, NOMINAL_HEAVY[run], NOMINAL_FELL[run], 2.0))
        results.append(trial('cnn', run, GUIDED_HEAVY[run], GUIDED_FELL[run], 2.0 + 0.1 * run))
    return results


def test_paired_differences_wins_and_sign_test_are_right():
    cnn = paired_table(table())['slope 0 deg']['cnn']
    heavy = cnn['heavy_slips_per_100']
    # per 100 footholds: guided 2, 4, 2, 12, 0, 4 against nominal 10 each; trial 6 dropped
    diffs = np.array([2, 4, 2, 12, 0, 4]) - 10.0
    assert heavy['n_folds'] == 6 and (heavy['wins_a'], heavy['wins_b']) == (5, 1)
    assert heavy['mean_difference'] == pytest.approx(diffs.mean())
    assert heavy['sign_test_p'] == pytest.approx(binomtest(5, 6, 0.5).pvalue)
    low, high = heavy['bootstrap_ci']
    assert diffs.min() < low < diffs.mean() < high < diffs.max()
    assert heavy['claim'] is None  # 6 pairs: p = 0.22, no claim
    falls = cnn['falls']
    assert (falls['wins_a'], falls['wins_b'], falls['ties']) == (3, 1, 3)
    assert falls['mean_difference'] == pytest.approx(-2 / 7)
    distance = cnn['distance_m']
    assert not distance['lower_is_better'] and distance['wins_a'] == 6 and distance['ties'] == 1
    assert distance['mean_difference'] == pytest.approx(0.1 * np.arange(7).mean())
    slip = cnn['mean_slip_m']
    assert slip['mean_difference'] == pytest.approx(0.02 * (diffs / 100).mean())


def test_a_clear_difference_is_claimed_and_shown():
    results = [
        r
        for run in range(8)
        for r in (trial('nominal', run, 10, False, 2.0), trial('svr', run, run % 3, False, 2.0))
    ]
    results.append(trial('nominal', 0, 3, False, 2.0, level='slope 10 deg'))
    paired = paired_table(results)
    heavy = paired['slope 0 deg']['svr']['heavy_slips_per_100']
    assert heavy['wins_a'] == 8 and heavy['sign_test_p'] == pytest.approx(2 / 256)
    assert heavy['bootstrap_ci'][1] < 0 and heavy['claim'] == 'svr'
    assert paired['slope 0 deg']['svr']['distance_m']['claim'] is None  # all ties
    assert 'svr' not in paired.get('slope 10 deg', {})  # svr did not walk it
    text = paired_markdown(paired)
    assert (
        '| slope 0 deg | svr | heavy slips / 100 footholds | 8 | 8 / 0 / 0 | sign test | 0.00781 |'
        in text
    )
    assert text.count('\n') == 2 + 5  # one row per metric


def test_learned_arms_are_paired_against_the_heuristic():
    results = [
        r
        for run in range(6)
        for r in (
            trial('nominal', run, 10, False, 2.0),
            trial('heuristic', run, 4, False, 2.0),
            trial('cnn', run, 2, False, 2.0),
        )
    ]
    table = learned_vs_heuristic(results)
    heavy = table['slope 0 deg']['cnn']['heavy_slips_per_100']
    assert set(table['slope 0 deg']) == {'cnn'} and heavy['b'] == 'heuristic'
    assert heavy['wins_a'] == 6 and heavy['mean_difference'] == pytest.approx(-4.0)
    assert 'arm vs heuristic' in paired_markdown(table, 'heuristic')
    assert learned_vs_heuristic([r for r in results if r.arm != 'heuristic']) == {}


def test_an_existing_walk_eval_json_is_reanalysed(tmp_path, capsys):
    from foothold_learning.closed_loop.walk_eval_paired import main
    from foothold_learning.closed_loop.walk_eval_report import write_outputs
    from foothold_learning.closed_loop.walk_eval_stats import metrics_table

    results = [
        trial(arm, run, h, False, 2.0)
        for run in range(3)
        for arm, h in (('nominal', 5), ('heuristic', 3), ('svr', 1))
    ]
    write_outputs(results, metrics_table(results), tmp_path, {'seed': 0})
    assert main([str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert '| slope 0 deg | svr | heavy slips / 100 footholds | 3 | 3 / 0 / 0 |' in out
    assert 'arm vs heuristic' in out
    assert out.count('| slope 0 deg | svr |') == 10  # 5 metrics against each baseline
