"""walk-eval: paired trials (same specs and seeds per arm) and its intervals."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import shutil

import numpy as np
import pytest

from foothold_learning.closed_loop.walk_eval import TrialResult, TrialSpec, make_specs, trial_seed
from foothold_learning.closed_loop.walk_eval_report import FIGURE_METRICS
from foothold_learning.closed_loop.walk_eval_stats import (
    bootstrap_interval,
    cell_metrics,
    check_pairing,
    wilson_interval,
)
from foothold_learning.errors import FootholdLearningError
from foothold_learning.learning_cli import main
from foothold_learning.walk_eval_cli import POSTURES as CLI_POSTURES
from foothold_learning.walk_eval_cli import gait_config_for, register, run_walk_eval
from foothold_sim.gait import POSTURES, GaitConfig, family_gait
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain


def synthetic_result(
    arm: str, run: int, fell: bool, footholds: int, heavy: int, distance_m: float
) -> TrialResult:
    spec = TrialSpec(
        't.json', 'terrain_000', 'slope 0 deg', run, trial_seed(0, 0, run), -1.5, 0.0, 0.0
    )
    slips = [0.03] * heavy + [0.005] * (footholds - heavy)
    return TrialResult(
        spec,
        arm,
        'roll_pitch' if fell else 'crossed',
        100.0,
        10.0,
        distance_m,
        footholds,
        heavy,
        slips,
        latencies_s=[0.001, 0.003],
    )


def test_wilson_interval_matches_known_values():
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_bootstrap_interval_brackets_the_mean_and_is_exact_for_constants():
    values = np.random.default_rng(1).normal(2.0, 1.0, 200)
    low, high = bootstrap_interval(values, np.mean, seed=0)
    assert low < values.mean() < high and high - low == pytest.approx(0.28, abs=0.06)
    assert bootstrap_interval(np.full(5, 3.0), np.mean, seed=0) == (3.0, 3.0)


def test_cell_metrics_on_a_synthetic_table():
    results = [
        synthetic_result('cnn', 0, False, 50, 5, 3.0),
        synthetic_result('cnn', 1, True, 50, 15, 1.0),
    ]
    m = cell_metrics(results)
    assert m['heavy_slips_per_100'] == pytest.approx(20.0)
    low, high = m['heavy_slips_per_100_ci']
    assert (low, high) == pytest.approx(tuple(100 * v for v in wilson_interval(20, 100)))
    assert m['falls_per_100_m'] == pytest.approx(25.0)  # 1 fall in 4 m
    assert m['crossing_share'] == 0.5 and m['falls'] == 1
    assert m['mean_slip_m'] == pytest.approx((20 * 0.03 + 80 * 0.005) / 100)
    assert m['speed_mps'] == pytest.approx(0.02)
    assert m['latency_ms_median'] == pytest.approx(2.0)
    standing_fall = synthetic_result('cnn', 2, True, 5, 0, 0.6)
    standing_fall.sim_time_s = 0.01  # slid 0.6 m while standing: no walking speed
    assert cell_metrics(results + [standing_fall])['speed_mps'] == pytest.approx(0.02)


def test_pairing_is_checked():
    paired = [
        synthetic_result(arm, run, False, 10, 1, 2.0)
        for arm in ('nominal', 'cnn')
        for run in (0, 1)
    ]
    check_pairing(paired)
    with pytest.raises(ValueError, match='pairing broken'):
        check_pairing(paired[:3])


@pytest.mark.slow
def test_walk_eval_pairs_real_trials_with_the_same_seed_per_arm(tmp_path):
    terrain = generate_terrain(TerrainConfig(size_px=257, slope_deg=5.0), seed=3)
    save_terrain(terrain, tmp_path / 'terrains')
    specs = make_specs(
        [tmp_path / 'terrains' / 'terrain_000.json'], 2, set_seed=4, rim_diameter_m=0.3
    )
    assert len({s.seed for s in specs}) == 2 and specs[0].x_m < 0  # starts low, uphill
    args = type(
        'Args',
        (),
        dict(
            terrains=str(tmp_path / 'terrains'),
            models=None,
            arms=['nominal', 'heuristic'],
            runs_per_terrain=1,
            out=str(tmp_path / 'out'),
            seed=4,
            rim_diameter_m=0.3,
            threads=1,
            record=True,
            workers=1,
            backend='local',
            ray_address=None,
            footholds_per_arm=None,
            max_runs_per_terrain=200,
        ),
    )()
    assert run_walk_eval(args) == 0
    payload = json.loads((tmp_path / 'out' / 'walk_eval.json').read_text())
    nominal, heuristic = payload['trials']
    assert nominal['spec'] == heuristic['spec'] and nominal['arm'] != heuristic['arm']
    assert nominal['spec']['seed'] == specs[0].seed
    assert payload['meta']['standing_height_m'] == GaitConfig().standing_height_m
    assert payload['meta']['posture'] == 'level'
    assert heuristic['latencies_s'] and not nominal['latencies_s']
    assert heuristic['fallbacks'] == nominal['fallbacks'] == 0  # the heuristic always answers
    for trial in (nominal, heuristic):  # every foothold has its outcome cause
        assert sum(trial['failure_causes'].values()) == trial['footholds'] > 0
    assert (tmp_path / 'out' / 'walk_eval_top_view.png').is_file()
    assert len(list((tmp_path / 'out' / 'recordings').rglob('*.json'))) == 2
    assert 'heuristic' in (tmp_path / 'out' / 'walk_eval.md').read_text()
    pair = payload['paired']['slope 5 deg, thesis steps']['heuristic']['distance_m']
    assert pair['n_folds'] == 1 and pair['b'] == 'nominal'
    assert 'Paired trials' in (tmp_path / 'out' / 'walk_eval.md').read_text()
    # Every trial says where its feet went and, when it did not cross, why.
    for trial in payload['trials']:
        assert trial['feet']['stances'] > 0 and trial['feet']['contact_travel_m']
        assert (trial['failure_cause'] == '') == trial['crossed']
    causes = payload['causes']['slope 5 deg, thesis steps']
    assert set(causes) == {'nominal', 'heuristic'} and causes['nominal']['runs'] == 1
    assert 'failures by cause' in (tmp_path / 'out' / 'walk_eval.md').read_text()
    assert_report_embeds_walk_eval(tmp_path, payload)


def assert_report_embeds_walk_eval(tmp_path, payload):
    """`foothold report` shows the table, every metric figure and the top view."""
    assert (
        main(['report', '--walk-eval', str(tmp_path / 'out'), '--out', str(tmp_path / 'r.html')])
        == 0
    )
    page = (tmp_path / 'r.html').read_text()
    figures = [f for f in payload['files'] if f.endswith('.png')]
    assert len(figures) == len(FIGURE_METRICS)
    for name in figures + ['paired top view']:
        assert f'alt="{name}" src="data:image/png;base64,' in page, name
    assert '<th>heavy slips / 100</th>' in page and '<td>heuristic</td>' in page
    assert '<th>smallest detectable effect</th>' in page  # the paired table is its own table
    campaign = tmp_path / 'campaign'
    shutil.copytree(
        tmp_path / 'out', campaign / 'walk_eval', ignore=shutil.ignore_patterns('recordings')
    )
    assert main(['report', '--campaign', str(campaign)]) == 0
    assert 'alt="paired top view"' in (campaign / 'report.html').read_text()


def test_terrains_the_models_were_trained_on_are_found(tmp_path):
    import h5py

    from foothold_learning.walk_eval_cli import trained_terrains

    config = TerrainConfig(size_px=65)
    train = save_terrain(generate_terrain(config, seed=1), tmp_path / 'train')
    held_out = save_terrain(generate_terrain(config, seed=2), tmp_path / 'eval')
    with h5py.File(tmp_path / 'd.h5', 'w') as f:
        f.attrs['terrains_dir'] = str(tmp_path / 'train')
    (tmp_path / 'models').mkdir()
    (tmp_path / 'models' / 'cnn.json').write_text(
        json.dumps({'dataset': {'path': str(tmp_path / 'd.h5')}})
    )
    assert trained_terrains(str(tmp_path / 'models'), [train, held_out]) == ([str(train)], '')
    (tmp_path / 'd.h5').unlink()
    same, note = trained_terrains(str(tmp_path / 'models'), [train])
    assert not same and 'cannot check' in note


def test_the_default_gait_is_untouched_and_height_or_posture_change_only_themselves(capsys):
    assert gait_config_for(None) is None  # run_trial then builds SimWorld's own default gait
    lower = gait_config_for(0.30)
    assert lower.standing_height_m == 0.30
    assert dataclasses.replace(lower, standing_height_m=0.34) == GaitConfig()
    sloped = gait_config_for(None, 'slope')
    assert sloped.posture == 'slope'
    assert dataclasses.replace(sloped, posture='level') == GaitConfig()
    parser = argparse.ArgumentParser(prog='foothold')
    register(parser.add_subparsers())
    with pytest.raises(SystemExit):
        parser.parse_args(
            ['walk-eval', '--terrains', 'x', '--out', 'y', '--standing-height-m', '0.5']
        )
    assert 'outside (0, 0.42) m' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        parser.parse_args(['walk-eval', '--terrains', 'x', '--out', 'y', '--posture', 'tilted'])
    assert "invalid choice: 'tilted'" in capsys.readouterr().err
    assert POSTURES == CLI_POSTURES
    family = gait_config_for(None, None, 'family')
    assert family == family_gait() and family.posture == 'slope'
    assert gait_config_for(0.30, None, 'family').standing_height_m == 0.30
    with pytest.raises(FootholdLearningError, match='--gait family walks the slope posture'):
        gait_config_for(None, 'level', 'family')
    args = parser.parse_args(['walk-eval', '--terrains', 'x', '--out', 'y', '--gait', 'family'])
    assert args.gait == 'family'
