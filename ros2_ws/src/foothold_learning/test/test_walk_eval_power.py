"""walk-eval's power: exact McNemar on crossings, smallest detectable effects, the random arm,
and trials on worker processes giving the same results as in one process."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.stats import binomtest

from foothold_learning import contract
from foothold_learning.closed_loop.random_arm import random_predictor
from foothold_learning.closed_loop.walk_eval import TrialResult, TrialSpec, make_specs, trial_seed
from foothold_learning.closed_loop.walk_eval_paired import MCNEMAR, SIGN_TEST, paired_table
from foothold_learning.closed_loop.walk_eval_power import (
    is_binary,
    mcnemar_exact,
    smallest_detectable_difference,
    smallest_detectable_share,
    smallest_discordant_count,
)
from foothold_learning.closed_loop.walk_eval_runner import JobSettings, TrialJob, run_jobs
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain


def test_mcnemar_counts_only_discordant_pairs():
    a = np.array([1, 1, 1, 1, 1, 1, 1, 0, 0, 1], bool)
    b = np.array([0, 0, 0, 0, 0, 0, 1, 0, 1, 1], bool)
    test = mcnemar_exact(a, b)
    assert (test['only_a'], test['only_b'], test['pairs']) == (6, 1, 10)
    assert test['p'] == pytest.approx(binomtest(6, 7, 0.5).pvalue)
    assert mcnemar_exact(a, a)['p'] == 1.0
    with pytest.raises(ValueError, match='equal 1-D shapes'):
        mcnemar_exact(a, b[:3])


def test_smallest_detectable_effects():
    # 5 of 5 one way gives p = 0.0625, 6 of 6 gives 0.031: six discordant pairs are needed
    assert smallest_discordant_count(0.05) == 6
    assert smallest_discordant_count(0.01) == 8
    assert smallest_detectable_share(60) == pytest.approx(0.1)
    assert math.isnan(smallest_detectable_share(5))
    d = np.array([1.0, -1.0] * 50)  # sd 1.005, n 100
    assert smallest_detectable_difference(d) == pytest.approx(2.8016 * d.std(ddof=1) / 10, 1e-3)
    assert math.isnan(smallest_detectable_difference(np.array([1.0, np.nan])))
    assert is_binary(np.array([0.0, 1.0, np.nan])) and not is_binary(np.array([0.0, 0.5]))


def _result(arm: str, run: int, crossed: bool) -> TrialResult:
    spec = TrialSpec(
        't.json', 'terrain_000', 'stones gap 6 cm', run, trial_seed(0, 0, run), 0, 0, 0
    )
    reason = 'crossed' if crossed else 'roll_pitch'
    return TrialResult(spec, arm, reason, 30.0, 3.0, 2.0, 40, 1, [0.01] * 40)


def test_paired_crossings_use_mcnemar_and_carry_the_detectable_effect():
    nominal = [False] * 10 + [True] * 2
    guided = [True] * 9 + [False] + [True, False]
    results = [_result('nominal', k, c) for k, c in enumerate(nominal)]
    results += [_result('cnn', k, c) for k, c in enumerate(guided)]
    cell = paired_table(results)['stones gap 6 cm']['cnn']
    crossed = cell['crossed']
    expected = mcnemar_exact(np.array(guided), np.array(nominal))
    assert crossed['test'] == MCNEMAR and cell['falls']['test'] == MCNEMAR
    assert cell['distance_m']['test'] == SIGN_TEST
    assert (crossed['wins_a'], crossed['wins_b']) == (expected['only_a'], expected['only_b'])
    assert crossed['sign_test_p'] == pytest.approx(expected['p'])
    assert crossed['claim'] == 'cnn' and crossed['smallest_detectable_effect'] == 0.5


def test_the_random_arm_is_seeded_by_the_trial():
    patches = contract.FootholdPatches(np.zeros((30, 4, 4)), np.zeros((30, 4, 4)), np.ones(30))
    first, again, other = (random_predictor(s)(patches) for s in (7, 7, 8))
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other) and len(np.unique(first)) == 30


def _same(r: TrialResult) -> dict:
    """What must not depend on the process: all but wall time and scorer latency."""
    skip = ('wall_time_s', 'latencies_s')
    return {k: v for k, v in dataclasses.asdict(r).items() if k not in skip}


@pytest.mark.slow
def test_trials_on_two_processes_equal_trials_in_one(tmp_path):
    terrain = generate_terrain(TerrainConfig(size_px=257, slope_deg=5.0), seed=3)
    save_terrain(terrain, tmp_path / 'terrains')
    specs = make_specs([tmp_path / 'terrains' / 'terrain_000.json'], 1, 4, rim_diameter_m=0.3)
    jobs = [TrialJob(specs[0], arm) for arm in ('nominal', 'random')]
    settings = JobSettings(None, 0.3, None, None, 1)
    one = run_jobs(jobs, settings, workers=1)
    two = run_jobs(jobs, settings, workers=2)

    assert [_same(r) for r in one] == [_same(r) for r in two]
    nominal, random = one[0], one[1]
    assert random.arm == 'random' and random.chosen_xy
    moved = np.hypot(*(np.array(random.chosen_xy) - np.array(random.nominal_xy)).T)
    assert np.mean(moved > 1e-6) > 0.5  # it moves most footholds: the cost of moving at all
    assert not nominal.chosen_xy


@pytest.mark.slow
def test_trials_as_ray_tasks_on_a_local_cluster_equal_trials_here(tmp_path):
    terrain = generate_terrain(TerrainConfig(size_px=257, slope_deg=5.0), seed=5)
    save_terrain(terrain, tmp_path / 'terrains')
    specs = make_specs([tmp_path / 'terrains' / 'terrain_000.json'], 1, 2, rim_diameter_m=0.3)
    jobs = [TrialJob(specs[0], 'random')]
    settings = JobSettings(None, 0.3, None, None, 1)
    here = run_jobs(jobs, settings)
    on_ray = run_jobs(jobs, settings, workers=1, backend='ray')
    assert _same(on_ray[0]) == _same(here[0]) and on_ray[0].footholds > 0
