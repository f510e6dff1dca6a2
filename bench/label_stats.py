"""Statistics for comparing slip labels of two physics settings (bench/physics_levers).

A variant keeps the labels when neither two-sample test on the per-foothold slips
(Mann-Whitney U, Kolmogorov-Smirnov) rejects at ALPHA and its heavy-slip rate lies inside the
baseline's Wilson 95 % interval.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence

from scipy import stats

ALPHA = 0.05  # per test and variant; several variants are compared, so read p near it loosely
Z_95 = 1.959963984540054  # two-sided 95 % normal quantile


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial rate (the normal interval fails near 0 %)."""
    if trials <= 0:
        raise ValueError(f'a rate needs at least one trial, got {trials}')
    if not 0 <= successes <= trials:
        raise ValueError(f'successes must be in 0..{trials}, got {successes}')
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    # At 0 or all successes the bound is exactly 0 or 1; rounding would leave 1e-18.
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def label_summary(slips_m: Sequence[float], heavy_m: float) -> dict:
    """Count, heavy-slip rate with its Wilson interval, median and mean of one label."""
    if not slips_m:
        raise ValueError('no footholds to summarise: walk longer or check the variant')
    heavy = sum(s > heavy_m for s in slips_m)
    low, high = wilson_interval(heavy, len(slips_m))
    return {
        'n': len(slips_m),
        'heavy': heavy,
        'heavy_rate': heavy / len(slips_m),
        'heavy_ci': (low, high),
        'median_m': statistics.median(slips_m),
        'mean_m': statistics.fmean(slips_m),
    }


def compare_labels(base_m: Sequence[float], variant_m: Sequence[float], heavy_m: float) -> dict:
    """Two-sample tests of a variant's slips against the baseline's, and the verdict."""
    base = label_summary(base_m, heavy_m)
    variant = label_summary(variant_m, heavy_m)
    mann_whitney = stats.mannwhitneyu(base_m, variant_m, alternative='two-sided')
    kolmogorov = stats.ks_2samp(base_m, variant_m)
    fisher = stats.fisher_exact(
        [
            [base['heavy'], base['n'] - base['heavy']],
            [variant['heavy'], variant['n'] - variant['heavy']],
        ]
    )
    low, high = base['heavy_ci']
    inside = low <= variant['heavy_rate'] <= high
    keeps = bool(mann_whitney.pvalue >= ALPHA and kolmogorov.pvalue >= ALPHA and inside)
    return {
        'base': base,
        'variant': variant,
        'mann_whitney_p': float(mann_whitney.pvalue),
        'ks_p': float(kolmogorov.pvalue),
        'ks_d': float(kolmogorov.statistic),
        'fisher_heavy_p': float(fisher.pvalue),
        'heavy_inside_base_ci': inside,
        'keeps_labels': keeps,
    }
