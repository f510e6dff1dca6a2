"""Paired comparison of two models over the same folds: wins, sign test, bootstrap CI.

The only place a "model A is better than model B" sentence is made: it appears when the
two-sided sign test over folds gives p < ALPHA and the paired bootstrap confidence interval
of the mean difference excludes zero. Otherwise the sentence makes no claim and says why.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import binomtest, bootstrap

from foothold_learning.evaluation.evaluation_configs import N_BOOTSTRAP

ALPHA = 0.05  # significance level of the claim
CONFIDENCE = 0.95  # of the paired bootstrap interval


def smallest_sign_test_p(n_folds: int) -> float:
    """The lowest two-sided sign-test p value n folds can give (all won by one side)."""
    return float(binomtest(n_folds, n_folds, 0.5).pvalue) if n_folds else 1.0


def paired_comparison(
    a: np.ndarray,
    b: np.ndarray,
    names: tuple[str, str],
    metric: str,
    lower_is_better: bool = True,
    n_bootstrap: int = N_BOOTSTRAP,
    confidence: float = CONFIDENCE,
    seed: int = 0,
) -> dict:
    """Compare per-fold values of model a and model b (same folds, same order).

    Wins count folds where a is better than b; ties are left out of the sign test. The
    bootstrap resamples folds (pairs kept together) and gives a percentile interval of the
    mean of a - b.
    """
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f'paired values need equal 1-D shapes, got {a.shape} and {b.shape}')
    diff = a - b
    better = diff < 0 if lower_is_better else diff > 0
    worse = diff > 0 if lower_is_better else diff < 0
    wins, losses = int(better.sum()), int(worse.sum())
    n = int(diff.size)
    p_value = float(binomtest(wins, wins + losses, 0.5).pvalue) if wins + losses else 1.0
    low = high = float(diff.mean()) if n > 1 else float('nan')  # one fold has no interval
    if n > 1 and np.ptp(diff) > 0:
        interval = bootstrap(
            (diff,),
            np.mean,
            n_resamples=n_bootstrap,
            confidence_level=confidence,
            method='percentile',
            rng=np.random.default_rng(seed),
        ).confidence_interval
        low, high = float(interval.low), float(interval.high)
    result = {
        'a': names[0],
        'b': names[1],
        'metric': metric,
        'lower_is_better': lower_is_better,
        'n_folds': n,
        'wins_a': wins,
        'wins_b': losses,
        'ties': n - wins - losses,
        'sign_test_p': p_value,
        'smallest_possible_p': smallest_sign_test_p(n),
        'mean_difference': float(diff.mean()) if n else float('nan'),
        'bootstrap_ci': [low, high],
        'confidence': confidence,
        'n_bootstrap': n_bootstrap,
        'alpha': ALPHA,
    }
    result['verdict'] = verdict(result)
    return result


def folds(n: int) -> str:
    """'1 fold', '4 folds'."""
    return f'{n} fold' + ('' if n == 1 else 's')


def format_ci(c: dict) -> str:
    """'[low, high]', or '-' without an interval (fewer than 2 folds; None after JSON)."""
    low, high = c['bootstrap_ci']
    if low is None or low != low:
        return '-'
    return f'[{low:.4g}, {high:.4g}]'


def verdict(c: dict) -> str:
    """One sentence; it names a better model only when the sign test and the CI agree."""
    ci = f'{100 * c["confidence"]:.0f} % CI of mean {c["a"]} - {c["b"]} {format_ci(c)}'
    evidence = (
        f'{c["a"]} better on {c["wins_a"]} of {folds(c["n_folds"])}, {c["b"]} on '
        f'{c["wins_b"]}; sign test p = {c["sign_test_p"]:.3g}; {ci}'
    )
    low, high = c['bootstrap_ci']
    excludes_zero = low is not None and (low > 0 or high < 0)  # NaN compares False
    if c['sign_test_p'] < c['alpha'] and excludes_zero:
        a_better = (c['mean_difference'] < 0) == c['lower_is_better']
        winner, loser = (c['a'], c['b']) if a_better else (c['b'], c['a'])
        return f'{winner} is better than {loser} on {c["metric"]} ({evidence}).'
    why = (
        f'sign test p >= {c["alpha"]:g}' if c['sign_test_p'] >= c['alpha'] else 'the CI includes 0'
    )
    if c['smallest_possible_p'] >= c['alpha']:
        why += (
            f'; with {folds(c["n_folds"])} no sign test can reach p < {c["alpha"]:g}, '
            f'the smallest possible p is {c["smallest_possible_p"]:.3g}'
        )
    return f'no claim on {c["metric"]}: {why} ({evidence}).'
