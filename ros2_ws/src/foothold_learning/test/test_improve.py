"""`foothold improve`: rounds of collection with the previous scorer, append, retrain, held-out
evaluation; its stop rule and its curve."""

from __future__ import annotations

import json
import math

import h5py
import numpy as np
import pytest

from foothold_learning.closed_loop.improve import pooled_crossing, round_seed, should_stop
from foothold_learning.closed_loop.improve_report import markdown, pooled
from foothold_learning.closed_loop.walk_eval import make_specs, run_trial
from foothold_learning.improve_cli import main
from foothold_learning.learning_cli import main as learning_main
from foothold_recorder.recording import read_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain


def test_the_loop_stops_when_held_out_crossing_stops_improving():
    assert not should_stop([0.2], 0.0, 1)
    assert not should_stop([0.2, 0.4], 0.0, 1)
    assert should_stop([0.2, 0.4, 0.4], 0.0, 1)  # no gain over the best
    assert should_stop([0.2, 0.4, 0.45], 0.1, 1)  # a gain below min_gain
    assert not should_stop([0.2, 0.4, 0.3], 0.0, 2)  # patience: one more round
    assert should_stop([0.2, 0.4, 0.3, 0.35], 0.0, 2)
    assert round_seed(0, 1) != round_seed(0, 2) and round_seed(3, 1) == round_seed(3, 1)


def _cell(runs, crossing, footholds, heavy_per_100):
    return {
        'runs': runs,
        'crossing_share': crossing,
        'footholds': footholds,
        'heavy_slips_per_100': heavy_per_100,
    }


def test_pooled_figures_count_runs_and_footholds_over_levels():
    table = {'a': {'cnn': _cell(4, 0.5, 100, 2.0)}, 'b': {'cnn': _cell(6, 1.0, 300, 1.0)}}
    assert pooled_crossing(table, 'cnn') == pytest.approx(8 / 10)
    rounds = [{'round': 0, 'collect_arm': 'nominal', 'recordings': 3, 'dataset_rows': 9,
               'heldout': table}]  # fmt: skip
    values, ci = pooled(rounds, 'cnn', 'heavy_slips_per_100')
    assert values[0] == pytest.approx(100 * 5 / 400) and ci[0, 0] < values[0] < ci[0, 1]
    assert '| 0 | nominal | 3 | 9 | cnn | 0.80 [' in markdown(rounds)


@pytest.mark.slow
def test_two_rounds_collect_with_the_previous_scorer_and_append(tmp_path):
    for seed, folder in ((1, 'train'), (2, 'heldout')):
        terrain = generate_terrain(TerrainConfig(size_px=257), seed=seed)
        save_terrain(terrain, tmp_path / folder)
    out = tmp_path / 'improve'
    code = main(
        [
            'improve',
            '--train-terrains', str(tmp_path / 'train'),
            '--heldout-terrains', str(tmp_path / 'heldout'),
            '--out', str(out),
            '--model', 'svr',
            '--rounds', '2',
            '--runs-per-terrain', '3',
            '--eval-runs-per-terrain', '1',
            '--rim-diameter-m', '0.3',
            '--seed', '5',
            '--patience', '2',
            '--explore-radius-m', '0.04',
            # a few dozen footholds: no heavy slip to rebalance on, keep the flagged rows
            '--train-args', '--no-rebalance --filters',
        ]
    )  # fmt: skip
    assert code == 0
    summary = json.loads((out / 'improve.json').read_text())
    assert summary['config']['explore_radius_m'] == 0.04
    first, second = summary['rounds']
    assert (first['collect_arm'], second['collect_arm']) == ('nominal', 'svr')
    assert first['recordings'] == second['recordings'] == 3
    with h5py.File(first['files']['dataset']) as a, h5py.File(second['files']['dataset']) as b:
        n_first, n_second = a['footholds/slip_m'].shape[0], b['footholds/slip_m'].shape[0]
    assert 0 < n_first < n_second == second['dataset_rows']  # round 1 appended to round 0
    svr_trials = [t for t in json.loads((out / 'round_01/heldout.json').read_text())['trials']
                  if t['arm'] == 'svr']  # fmt: skip
    assert svr_trials and svr_trials[0]['latencies_s']  # the round's scorer chose footholds
    assert (out / 'improve_curve.png').stat().st_size > 0
    assert not math.isnan(second['crossing_share'])
    assert '| 1 | svr | 3 |' in (out / 'improve.md').read_text()
    # `foothold report` shows the per-round table and curve
    assert learning_main(['report', '--improve', str(out), '--out', str(tmp_path / 'r.html')]) == 0
    page = (tmp_path / 'r.html').read_text()
    assert 'alt="improve curve" src="data:image/png;base64,' in page
    assert '<td>svr</td>' in page and 'explore radius 0.04 m' in page


def _first_touchdowns(folder) -> np.ndarray:
    (path,) = sorted(folder.glob('*.json*'))
    return np.array([f.foot_position[0, :2] for f in read_recording(path).footholds])


@pytest.mark.slow
def test_collection_explores_around_the_arms_choice_and_radius_0_changes_nothing(tmp_path):
    save_terrain(generate_terrain(TerrainConfig(size_px=257), seed=1), tmp_path / 't')
    (spec,) = make_specs([tmp_path / 't' / 'terrain_000.json'], 1, 5, 0.3)
    walks = {}
    for name, radius in (('plain', None), ('zero', 0.0), ('explore', 0.05), ('again', 0.05)):
        extra = {} if radius is None else {'explore_radius_m': radius}
        run_trial(spec, 'nominal', None, 0.3, tmp_path / name, **extra)
        walks[name] = _first_touchdowns(tmp_path / name)
    assert np.array_equal(walks['plain'], walks['zero'])  # radius 0: the nominal crawl
    assert np.array_equal(walks['explore'], walks['again'])  # seeded by the trial
    n = min(len(walks['plain']), len(walks['explore']))
    assert n > 8
    moved = np.hypot(*(walks['explore'][4:n] - walks['plain'][4:n]).T)
    assert np.median(moved) > 0.01  # the swings after the start went elsewhere


def test_an_explore_radius_beyond_the_reach_is_refused_in_one_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(['improve', '--train-terrains', 'a', '--heldout-terrains', 'b', '--out', 'c',
              '--explore-radius-m', '0.5'])  # fmt: skip
    assert exit_info.value.code == 2
    assert "foothold selector's reach" in capsys.readouterr().err
