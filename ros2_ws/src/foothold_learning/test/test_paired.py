"""Paired comparison across folds: wins, sign test p, bootstrap CI, and when it may claim."""

from __future__ import annotations

import numpy as np
import pytest

from foothold_learning.evaluation.paired import paired_comparison, smallest_sign_test_p


def test_six_of_six_wins_give_p_one_in_32_and_a_claim():
    svr = np.array([0.010, 0.012, 0.011, 0.013, 0.009, 0.010])
    cnn = svr - np.array([0.001, 0.002, 0.001, 0.003, 0.002, 0.003])
    c = paired_comparison(cnn, svr, ('cnn', 'svr'), 'rmse_m', n_bootstrap=2000)
    assert (c['wins_a'], c['wins_b'], c['ties']) == (6, 0, 0)
    assert c['sign_test_p'] == pytest.approx(2 / 2**6)  # two-sided binomial
    assert c['mean_difference'] == pytest.approx(-0.002)
    low, high = c['bootstrap_ci']
    assert -0.003 <= low < -0.002 < high <= -0.001  # inside the range of the differences
    assert c['verdict'].startswith('cnn is better than svr on rmse_m')


def test_five_folds_can_never_support_a_claim():
    a = np.arange(5.0)
    c = paired_comparison(a, a + 1.0, ('cnn', 'svr'), 'rmse_m')
    assert c['sign_test_p'] == pytest.approx(0.0625) == smallest_sign_test_p(5)
    assert c['bootstrap_ci'] == [-1.0, -1.0]  # constant differences: a degenerate interval
    assert c['verdict'].startswith('no claim on rmse_m')
    assert 'smallest possible p is 0.0625' in c['verdict']


def test_ties_are_left_out_and_higher_is_better_metrics_flip_the_sign():
    auc_cnn = np.array([0.9, 0.8, 0.7, 0.7])
    auc_svr = np.array([0.8, 0.9, 0.6, 0.7])
    c = paired_comparison(auc_cnn, auc_svr, ('cnn', 'svr'), 'roc_auc', lower_is_better=False)
    assert (c['wins_a'], c['wins_b'], c['ties']) == (2, 1, 1)
    assert c['sign_test_p'] == pytest.approx(1.0)  # binomial(2 of 3), two-sided
    assert c['mean_difference'] == pytest.approx(0.025)


def test_unequal_fold_counts_are_refused():
    with pytest.raises(ValueError, match='equal 1-D shapes'):
        paired_comparison(np.zeros(3), np.zeros(4), ('a', 'b'), 'rmse_m')


def test_one_fold_has_no_interval_and_no_claim():
    c = paired_comparison(np.array([0.004]), np.array([0.005]), ('cnn', 'svr'), 'rmse_m')
    assert np.isnan(c['bootstrap_ci']).all() and c['sign_test_p'] == 1.0
    assert c['verdict'].startswith('no claim') and 'with 1 fold no sign test' in c['verdict']
