"""Per level and arm: crossing share (Wilson), failures by cause, and where the feet went.

The table of `bench/family_ladder` (docs/crawl_on_families.md), from walk-eval TrialResults
that carry `failure_cause` and `feet` (closed_loop.walk_eval_feet).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from foothold_learning.closed_loop.walk_eval_feet import CAUSES, FOOTHOLD_CAUSES
from foothold_learning.closed_loop.walk_eval_stats import wilson_interval


def _percentile_cm(values: list[float], q: float) -> float:
    return float(np.percentile(values, q) * 100.0) if values else float('nan')


def ladder_cell(results: list) -> dict:
    """Numbers of one (level, arm) cell."""
    runs = len(results)
    crossed = sum(r.crossed for r in results)
    causes = {cause: sum(r.failure_cause == cause for r in results) for cause in CAUSES}
    failed = runs - crossed
    at_foothold = sum(causes[c] for c in FOOTHOLD_CAUSES)
    travel = [t for r in results for t in r.feet.get('contact_travel_m', [])]
    shift = [t for r in results for t in r.feet.get('shift_path_m', [])]
    landed = sum(r.feet.get('landed_supported', 0) for r in results)
    to_gap = sum(r.feet.get('supported_to_gap', 0) for r in results)
    low, high = wilson_interval(crossed, runs)
    gap_low, gap_high = wilson_interval(to_gap, landed)
    return {
        'runs': runs,
        'crossed': crossed,
        'crossing': crossed / runs if runs else float('nan'),
        'crossing_ci': [low, high],
        'causes': causes,
        'failed': failed,
        'foothold_share_of_failed': at_foothold / failed if failed else float('nan'),
        'gait_share_of_runs': causes['gait'] / runs if runs else float('nan'),
        'stances': len(travel),
        'travel_median_cm': _percentile_cm(travel, 50),
        'travel_p90_cm': _percentile_cm(travel, 90),
        'shift_path_p90_cm': _percentile_cm(shift, 90),
        'landed_supported': landed,
        'supported_to_gap': to_gap,
        'supported_to_gap_ci': [gap_low, gap_high],
        'start_unsupported': sum(r.feet.get('start_unsupported', 0) for r in results),
        'swings_chosen': sum(len(getattr(r, 'chosen_xy', [])) for r in results),
        'unsafe_choices': sum(r.feet.get('unsafe_choices', 0) for r in results),
    }


def ladder_table(results: list, level_of: Callable[[object], str]) -> dict[str, dict[str, dict]]:
    """table[level][arm] = ladder_cell(...), levels and arms in the order first seen."""
    groups: dict[str, dict[str, list]] = {}
    for r in results:
        groups.setdefault(level_of(r), {}).setdefault(r.arm, []).append(r)
    return {
        level: {arm: ladder_cell(cell) for arm, cell in arms.items()}
        for level, arms in groups.items()
    }


def _share(x: float) -> str:
    return '-' if x != x else f'{x:.2f}'


def ladder_markdown(table: dict[str, dict[str, dict]]) -> str:
    """The table as markdown (one row per level and arm)."""
    head = (
        '| level | arm | runs | crossing [95 % CI] | '
        + ' | '.join(CAUSES)
        + ' | at a foothold / failed | gait / runs | contact travel median / p90 [cm] | '
        'ball shift path p90 [cm] | landed supported -> ended in gap | starts off support | '
        'guided swings without a safe choice |'
    )
    lines = [head, '|' + '---|' * (head.count('|') - 1)]
    for level, arms in table.items():
        for arm, c in arms.items():
            low, high = c['crossing_ci']
            causes = ' | '.join(str(c['causes'][k]) for k in CAUSES)
            lines.append(
                f'| {level} | {arm} | {c["runs"]} | {c["crossing"]:.2f} [{low:.2f}, {high:.2f}]'
                f' | {causes} | {_share(c["foothold_share_of_failed"])} | '
                f'{_share(c["gait_share_of_runs"])} | {c["travel_median_cm"]:.1f} / '
                f'{c["travel_p90_cm"]:.1f} | {c["shift_path_p90_cm"]:.1f} | '
                f'{c["supported_to_gap"]} of {c["landed_supported"]} | {c["start_unsupported"]} | '
                f'{c["unsafe_choices"]} of {c["swings_chosen"]} |'
            )
    return '\n'.join(lines) + '\n'
