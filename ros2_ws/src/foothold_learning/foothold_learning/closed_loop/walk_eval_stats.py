"""Per-arm, per-level metrics of walk-eval with 95 % intervals (Wilson for rates, bootstrap
for means and per-distance ratios).

Rates pool their counts over the runs of a cell (heavy slips over footholds, crossings over
runs). Footholds of one run are not independent, so the Wilson interval of the heavy-slip
rate is optimistic; the bootstrap intervals resample whole runs.
"""

from __future__ import annotations

import math

import numpy as np

Z_95 = 1.959963984540054  # two-sided 95 % normal quantile
BOOTSTRAP_RESAMPLES = 2000
PER_100 = 100.0
# Speed needs this much walking: a run that fell or slid off while standing (before or just
# after the walk command) has a distance but no walking time, and no speed.
MIN_WALKING_TIME_S = 1.0


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion; (nan, nan) without trials."""
    if trials <= 0:
        return math.nan, math.nan
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2.0 * trials)) / denom
    half = z * math.sqrt(p * (1.0 - p) / trials + z * z / (4.0 * trials * trials)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def bootstrap_interval(
    values: np.ndarray, statistic, seed: int, resamples: int = BOOTSTRAP_RESAMPLES
) -> tuple[float, float]:
    """Percentile bootstrap 95 % interval of statistic(rows) over resampled rows."""
    values = np.asarray(values)
    if len(values) == 0:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    index = rng.integers(0, len(values), size=(resamples, len(values)))
    stats = np.array([statistic(values[i]) for i in index], dtype=np.float64)
    stats = stats[np.isfinite(stats)]
    if stats.size == 0:
        return math.nan, math.nan
    low, high = np.percentile(stats, [2.5, 97.5])
    return float(low), float(high)


def _ratio(rows: np.ndarray) -> float:
    """Sum of column 0 over sum of column 1, per 100 (falls per 100 m)."""
    total = rows[:, 1].sum()
    return PER_100 * rows[:, 0].sum() / total if total > 0 else math.nan


def cell_metrics(results: list, seed: int = 0) -> dict:
    """Metrics of one (arm, level) cell from its TrialResults."""
    footholds = sum(r.footholds for r in results)
    heavy = sum(r.heavy_slips for r in results)
    runs = len(results)
    crossed = sum(r.crossed for r in results)
    falls = np.array([[float(r.fell), r.distance_m] for r in results])
    slips = np.array([s for r in results for s in r.slips_m])
    per_run_mean = np.array([np.mean(r.slips_m) if r.slips_m else np.nan for r in results])
    distance = np.array([r.distance_m for r in results])
    speed = np.array(
        [
            r.distance_m / r.sim_time_s if r.sim_time_s >= MIN_WALKING_TIME_S else np.nan
            for r in results
        ]
    )
    latency_ms = np.array([x for r in results for x in r.latencies_s]) * 1e3
    wall = sum(r.wall_time_s for r in results)
    sim = sum(r.sim_time_s for r in results)
    heavy_low, heavy_high = wilson_interval(heavy, footholds)
    cross_low, cross_high = wilson_interval(crossed, runs)
    finite_runs = per_run_mean[np.isfinite(per_run_mean)]
    return {
        'runs': runs,
        'footholds': footholds,
        'heavy_slips_per_100': PER_100 * heavy / footholds if footholds else math.nan,
        'heavy_slips_per_100_ci': [PER_100 * heavy_low, PER_100 * heavy_high],
        'mean_slip_m': float(slips.mean()) if slips.size else math.nan,
        'mean_slip_m_ci': list(bootstrap_interval(finite_runs, np.mean, seed)),
        'falls': int(falls[:, 0].sum()) if runs else 0,
        'falls_per_100_m': _ratio(falls) if runs else math.nan,
        'falls_per_100_m_ci': list(bootstrap_interval(falls, _ratio, seed + 1)),
        'distance_m': float(distance.mean()) if runs else math.nan,
        'distance_m_ci': list(bootstrap_interval(distance, np.mean, seed + 2)),
        'speed_mps': float(np.nanmean(speed)) if runs else math.nan,
        'speed_mps_ci': list(bootstrap_interval(speed[np.isfinite(speed)], np.mean, seed + 3)),
        'crossing_share': crossed / runs if runs else math.nan,
        'crossing_share_ci': [cross_low, cross_high],
        'latency_ms_median': float(np.median(latency_ms)) if latency_ms.size else math.nan,
        'latency_ms_p99': float(np.percentile(latency_ms, 99)) if latency_ms.size else math.nan,
        'swings_scored': int(latency_ms.size),
        'sim_s_per_wall_s': sim / wall if wall > 0 else math.nan,
    }


def metrics_table(results: list, seed: int = 0) -> dict[str, dict[str, dict]]:
    """{level: {arm: cell metrics}} over all results."""
    table: dict[str, dict[str, dict]] = {}
    for level in sorted({r.spec.level for r in results}):
        arms = list(dict.fromkeys(r.arm for r in results))
        table[level] = {
            arm: cell_metrics([r for r in results if r.spec.level == level and r.arm == arm], seed)
            for arm in arms
        }
    return table


def check_pairing(results: list) -> None:
    """Raise ValueError unless every arm walked exactly the same trial specs."""
    by_arm: dict[str, list] = {}
    for r in results:
        by_arm.setdefault(r.arm, []).append(r.spec)
    specs = [sorted(v, key=lambda s: (s.terrain_id, s.run_index)) for v in by_arm.values()]
    if any(s != specs[0] for s in specs[1:]):
        raise ValueError(f'arms {sorted(by_arm)} did not walk the same trials; pairing broken')
