"""The label statistics of bench/physics_levers on synthetic slips (no physics is run)."""

from __future__ import annotations

import importlib.machinery
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / 'bench'
sys.path.insert(0, str(BENCH))

from label_stats import compare_labels, label_summary, wilson_interval  # noqa: E402

HEAVY_M = 0.02


def _load_bench(name: str) -> object:
    """Import an extension-less bench script as a module."""
    loader = importlib.machinery.SourceFileLoader(name, str(BENCH / name))
    module = importlib.util.module_from_spec(importlib.util.spec_from_loader(name, loader))
    sys.modules[name] = module  # dataclasses look their module up while the file runs
    loader.exec_module(module)
    return module


def _slips(seed: int, n: int, scale_m: float = 0.006, heavy_share: float = 0.02) -> list[float]:
    """Lognormal-ish slips with a share of heavy slips (2-3 cm), as a walk produces."""
    rng = np.random.default_rng(seed)
    slips = rng.gamma(2.0, scale_m / 2.0, n).clip(max=0.019)
    heavy = rng.random(n) < heavy_share
    slips[heavy] = rng.uniform(0.021, 0.03, heavy.sum())
    return slips.tolist()


def test_wilson_interval_matches_known_values_and_stays_inside_0_1() -> None:
    low, high = wilson_interval(20, 1000)
    assert low == pytest.approx(0.01299, abs=1e-4)
    assert high == pytest.approx(0.03068, abs=1e-4)
    low, high = wilson_interval(0, 100)
    assert low == 0.0
    assert high == pytest.approx(0.0370, abs=1e-4)
    assert wilson_interval(50, 50)[1] == 1.0


def test_bad_counts_and_empty_labels_are_refused_with_a_reason() -> None:
    with pytest.raises(ValueError, match='at least one trial'):
        wilson_interval(0, 0)
    with pytest.raises(ValueError, match='0..10'):
        wilson_interval(11, 10)
    with pytest.raises(ValueError, match='no footholds'):
        label_summary([], HEAVY_M)


def test_same_distribution_keeps_labels_and_a_shift_or_more_heavy_slips_does_not() -> None:
    base = _slips(1, 3000)
    same = compare_labels(base, _slips(2, 3000), HEAVY_M)
    assert same['keeps_labels']
    assert same['mann_whitney_p'] > 0.05 and same['ks_p'] > 0.05
    low, high = same['base']['heavy_ci']
    assert low < same['variant']['heavy_rate'] < high

    shifted = compare_labels(base, _slips(3, 3000, scale_m=0.0068), HEAVY_M)
    assert shifted['mann_whitney_p'] < 0.01 and not shifted['keeps_labels']

    heavier = compare_labels(base, _slips(4, 3000, heavy_share=0.04), HEAVY_M)
    assert not heavier['heavy_inside_base_ci'] and not heavier['keeps_labels']
    assert heavier['fisher_heavy_p'] < 0.01


def test_bench_table_compares_every_variant_with_the_first() -> None:
    levers = _load_bench('physics_levers')

    def result(name: str, cpu_s: float, slips: list[float]) -> dict:
        return {
            'variant': name,
            'note': name,
            'physics': {},
            'engine': {},
            'sim_s': 100.0,
            'cpu_s': cpu_s,
            'slips': {'foot_slip_m': slips, 'slip_m': slips},
            'reasons': {'roll_pitch': 2},
            'timeouts': 0,
            'window_moves': 5,
            'window_escapes': 0,
        }

    rows = levers.summarise(
        [
            result('today', 12.0, _slips(1, 3000)),
            result('cheap', 9.0, _slips(2, 3000)),
            result('shifted', 9.0, _slips(3, 3000, scale_m=0.0068)),
        ]
    )
    assert [r['cpu_ratio_to_first'] for r in rows] == pytest.approx([1.0, 0.75, 0.75])
    assert rows[1]['footholds_per_cpu_s'] == pytest.approx(3000 / 9.0)
    # A campaign's simulator share (0.123 of 0.169 CPU s per sim s) shrinks to 0.75.
    assert rows[0]['campaign_footholds_per_cpu_s'] == pytest.approx(8.57)
    assert rows[1]['campaign_footholds_per_cpu_s'] == pytest.approx(
        8.57 * 0.169 / (0.169 - 0.123 * 0.25)
    )
    assert rows[0]['deviations_per_sim_min'] == {'roll_pitch': pytest.approx(1.2)}
    lines = levers.table(rows).splitlines()
    assert len(lines) == 2 + 3
    assert [line.rstrip(' |').split(' | ')[-1] for line in lines[2:]] == ['yes', 'yes', 'no']
    head, *body = [line.strip('| ').split(' | ') for line in lines[:1] + lines[2:]]
    assert all(len(cells) == len(head) for cells in body)  # every value under its column
    estimate = head.index('campaign footholds / CPU s (est.)')
    assert float(body[1][estimate]) == pytest.approx(rows[1]['campaign_footholds_per_cpu_s'], 1e-2)


def test_table_is_remade_from_a_partial_file_with_todays_settings_first(tmp_path: Path) -> None:
    levers = _load_bench('physics_levers')
    partial = [
        {
            'variant': name,
            'note': name,
            'physics': {},
            'engine': {},
            'sim_s': 50.0,
            'cpu_s': cpu_s,
            'slips': {'foot_slip_m': _slips(seed, 500), 'slip_m': _slips(seed, 500)},
            'reasons': {},
            'timeouts': 0,
            'window_moves': 1,
            'window_escapes': 0,
        }
        for name, cpu_s, seed in (('iter20', 5.0, 2), ('today', 6.0, 1))
    ]
    source = tmp_path / 'run.partial.json'
    source.write_text(json.dumps(partial))
    out = tmp_path / 'table'
    assert levers.main(['--table-from', str(source), '--out', str(out)]) == 0
    rows = json.loads(out.with_suffix('.json').read_text())['rows']
    assert [r['variant'] for r in rows] == ['today', 'iter20']
    assert rows[1]['cpu_ratio_to_first'] == pytest.approx(5.0 / 6.0)
    assert '| iter20 |' in out.with_suffix('.md').read_text()
    (tmp_path / 'bad.json').write_text('{not json')
    assert levers.main(['--table-from', str(tmp_path / 'bad.json'), '--out', str(out)]) == 2
