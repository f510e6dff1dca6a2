"""Ranking metrics, tail rates, the small-set warning and the scorecard's baselines."""

from __future__ import annotations

import numpy as np
import pytest

from foothold_learning.evaluation.metrics import (
    MIN_SET_FOOTHOLDS,
    MIN_SET_HEAVY,
    ranking_metrics,
    size_warning,
    tail_heavy_rate,
)
from foothold_learning.evaluation.scorecard import score_set, training_baseline
from foothold_learning.reporting.tables import scorecard_markdown

BOUNDARY_M = 0.02


def test_a_perfect_ranking_has_auc_1_and_all_heavy_slips_in_the_riskiest_tail():
    target = np.r_[np.full(90, 0.01), np.full(10, 0.05)]
    result = ranking_metrics(target, target, BOUNDARY_M)
    assert result['roc_auc'] == 1.0 and result['average_precision'] == 1.0
    assert result['heavy_rate_riskiest'] == 1.0 and result['heavy_rate_safest'] == 0.0


def test_a_constant_score_has_no_skill_whatever_the_row_order():
    target = np.r_[np.full(10, 0.05), np.full(90, 0.01)]  # heavy rows first
    result = ranking_metrics(np.full(100, 0.02), target, BOUNDARY_M)
    assert result['roc_auc'] == 0.5
    assert result['average_precision'] == pytest.approx(0.1)
    assert result['heavy_rate_safest'] == pytest.approx(0.1)
    assert result['heavy_rate_riskiest'] == pytest.approx(0.1)


def test_tail_rate_counts_the_lowest_and_highest_tenth():
    score = np.arange(20, dtype=float)  # the 2 safest are rows 0, 1; the 2 riskiest 18, 19
    heavy = np.zeros(20, dtype=bool)
    heavy[[1, 18, 19]] = True
    assert tail_heavy_rate(score, heavy, 0.1, riskiest=False) == 0.5
    assert tail_heavy_rate(score, heavy, 0.1, riskiest=True) == 1.0


def test_one_class_sets_have_no_auc():
    result = ranking_metrics(np.arange(5.0), np.full(5, 0.01), BOUNDARY_M)
    assert result['roc_auc'] is None and result['average_precision'] is None


def test_small_sets_are_named_shown_without_ratios_and_ranked_with_a_caveat():
    assert size_warning(MIN_SET_FOOTHOLDS, MIN_SET_HEAVY) is None
    assert '49 footholds' in size_warning(MIN_SET_FOOTHOLDS - 1, MIN_SET_HEAVY)
    assert '9 heavy slips' in size_warning(500, MIN_SET_HEAVY - 1)
    slip = np.array([0.01, 0.01, 0.03, 0.05], dtype=np.float32)
    baseline = training_baseline(np.r_[slip, 0.0], np.arange(5), 'natural')
    card = score_set({'svr': slip + 0.001}, slip, baseline, BOUNDARY_M, ranking=True)
    assert card['n'] == 4 and card['n_heavy'] == 2 and card['warning']
    text = '\n'.join(scorecard_markdown('tiny set', card))
    assert 'n = 4 footholds, 2 heavy slips' in text and 'too small to say anything' in text
    ranking_head = next(line for line in text.splitlines() if 'ROC-AUC 0.5' in line)
    assert 'Indicative only: 2 heavy slips' in ranking_head
    assert any(line.startswith('| svr | 1.000 |') for line in text.splitlines())
    svr_row = next(line for line in text.splitlines() if line.startswith('| svr |'))
    assert svr_row.endswith('| - |')  # the ratio is not shown


def test_baselines_are_the_mean_and_median_of_the_given_training_rows():
    slip = np.array([0.0, 0.01, 0.02, 0.09, 1.0])
    baseline = training_baseline(slip, np.array([0, 1, 2, 3]), 'balanced')
    assert baseline.mean_m == pytest.approx(0.03) and baseline.median_m == pytest.approx(0.015)
    assert baseline.train_set == 'rebalanced training set' and baseline.n_train == 4
