"""What a walk-eval sample can show: exact McNemar on crossings, smallest detectable effects.

A benchmark that finds no difference means little unless it says which difference it could
have found. Every paired comparison therefore carries the smallest effect its sample detects:
- on a per-trial yes/no outcome (crossed, fell) the paired test is the exact McNemar test,
  a two-sided binomial test on the discordant pairs; the smallest detectable effect is the
  smallest difference in share that, with every discordant pair on one side, gives p < alpha;
- on a per-trial number (heavy slips per 100 footholds, mean slip, distance) it is the normal
  approximation 2.80 sigma / sqrt(n) of the difference that a two-sided test at alpha = 0.05
  finds with 80 % power, sigma being the spread of the observed paired differences.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.stats import binomtest, norm

ALPHA = 0.05  # two-sided significance of the claims (evaluation.paired.ALPHA)
POWER = 0.80  # the conventional power of a detectable effect


def mcnemar_exact(a: np.ndarray, b: np.ndarray) -> dict:
    """Exact McNemar test of paired booleans a, b (same trials, same order)."""
    a, b = np.asarray(a, dtype=bool), np.asarray(b, dtype=bool)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f'paired outcomes need equal 1-D shapes, got {a.shape} and {b.shape}')
    only_a, only_b = int(np.sum(a & ~b)), int(np.sum(~a & b))
    discordant = only_a + only_b
    p_value = float(binomtest(only_a, discordant, 0.5).pvalue) if discordant else 1.0
    return {'pairs': int(a.size), 'only_a': only_a, 'only_b': only_b, 'p': p_value}


def smallest_discordant_count(alpha: float = ALPHA) -> int:
    """Fewest discordant pairs, all on one side, whose exact two-sided test gives p < alpha."""
    k = 1
    while binomtest(k, k, 0.5).pvalue >= alpha:
        k += 1
    return k


def smallest_detectable_share(pairs: int, alpha: float = ALPHA) -> float:
    """Smallest difference in a paired share that `pairs` trials can show (NaN if none)."""
    k = smallest_discordant_count(alpha)
    return k / pairs if pairs >= k else math.nan


def smallest_detectable_difference(
    differences: np.ndarray, alpha: float = ALPHA, power: float = POWER
) -> float:
    """Smallest mean paired difference detectable with this spread and count (NaN if n < 2)."""
    d = np.asarray(differences, dtype=np.float64)
    d = d[np.isfinite(d)]
    if d.size < 2:
        return math.nan
    z = norm.ppf(1.0 - alpha / 2.0) + norm.ppf(power)
    return float(z * d.std(ddof=1) / math.sqrt(d.size))


def is_binary(values: np.ndarray) -> bool:
    """True when every finite value is 0 or 1 (a yes/no outcome per trial)."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    return bool(v.size) and bool(np.all((v == 0.0) | (v == 1.0)))
