"""Reproducible campaigns: `foothold collect --runs N --seed S` gives the same footholds.

Real graphs (simulator, robot supervisor, recorder) in lockstep on a small generated terrain.
Campaign A: one worker doing all runs in one graph. Campaign B, same seed: two workers, one
run per graph, in two sessions (the second resumes it and extends --runs), so runs land on
other workers, after other runs and after graph restarts. Both datasets (`foothold dataset
build`) must have equal labels; campaign C, another seed, must not; campaign D, as A but with
graphs of one process (`--graph-process one`), must give A's labels too.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest

from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.short_runs import (
    TERRAIN_SIZE_PX,
    ShortRuns,
    collect_argv,
    labels,
)
from process_supervisor.cli import main as collect_main
from process_supervisor.graph_process import COMPOSED_GRAPH

# Domains of this test only (faults 210+, graph harness 100-199, campaigns 40+, soak 80+).
DOMAIN_ID_BASE = 216
RUNS = 4
SEED, OTHER_SEED = 7, 8


def collect(terrains: Path, out: Path, *extra: str, graph_process: str = 'three') -> None:
    """One `foothold collect` session; it must end with every worker done (exit 0)."""
    argv = collect_argv(terrains, out, DOMAIN_ID_BASE, *extra)
    assert collect_main(argv, graph_builder=ShortRuns(graph_process)) == 0


@pytest.fixture(scope='module')
def datasets(tmp_path_factory) -> dict[str, dict[tuple[str, int], tuple[float, float]]]:
    root = tmp_path_factory.mktemp('reproducible')
    terrains = root / 'terrains'
    save_terrain(generate_terrain(TerrainConfig(size_px=TERRAIN_SIZE_PX), seed=11), terrains)
    collect(terrains, root / 'a', '--runs', str(RUNS), '--seed', str(SEED))
    collect(
        terrains,
        root / 'b',
        '--runs',
        str(RUNS // 2),
        '--seed',
        str(SEED),
        '--workers',
        '2',
        '--runs-per-graph',
        '1',
    )
    collect(
        terrains, root / 'b', '--runs', str(RUNS), '--workers', '2', '--runs-per-graph', '1'
    )  # resumed: keeps the seed, does runs 2 and 3
    collect(terrains, root / 'c', '--runs', '2', '--seed', str(OTHER_SEED))
    # The same runs by graphs of one process (--graph-process one).
    collect(terrains, root / 'd', '--runs', str(RUNS), '--seed', str(SEED), graph_process='one')
    return {name: labels(root / name, terrains) for name in 'abcd'} | {
        's002': {p.name for p in (root / 'b').glob('recordings/s002-*/*.json.gz')},
        'summary_a': json.loads((root / 'a' / 'summary.json').read_text()),
        'summary_d': json.loads((root / 'd' / 'summary.json').read_text()),
    }


def test_same_seed_gives_equal_labels_whatever_the_workers_and_restarts(datasets):
    a, b = datasets['a'], datasets['b']
    assert {run for run, _ in a} == {f'run_r{i:06d}_terrain_000' for i in range(RUNS)}
    assert len(a) >= 4 * RUNS
    assert a == b  # same footholds, bit-identical labels (ball centre and contact point)
    assert all(math.isfinite(label) for pair in a.values() for label in pair)
    assert datasets['s002'] == {
        'run_r000002_terrain_000.json.gz',
        'run_r000003_terrain_000.json.gz',
    }


def test_another_seed_gives_other_footholds(datasets):
    a, c = datasets['a'], datasets['c']
    assert set(a) & set(c)  # the same run names ...
    assert sorted(a.values()) != sorted(c.values())  # ... other placements, other labels


def test_summary_shows_the_cpu_of_every_process_kind_per_simulated_second(datasets):
    summary = datasets['summary_a']
    cpu = summary['cpu']
    kinds = ('simulator', 'robot_supervisor', 'recorder', 'process_supervisor')
    assert set(cpu['cpu_s_per_sim_s']) == set(kinds)
    assert all(cpu['cpu_s'][kind] > 0 for kind in kinds)
    per_sim_s = cpu['cpu_s_per_sim_s']
    # Plausible, not timing: the simulator steps the physics, so it costs the most, and the
    # processes cannot have used more CPU than all cores for the whole wall time.
    assert per_sim_s['simulator'] > max(per_sim_s['robot_supervisor'], per_sim_s['recorder'])
    assert cpu['cpu_s_total'] <= summary['wall_time_s'] * os.cpu_count()
    assert cpu['cpu_s_total'] == pytest.approx(sum(cpu['cpu_s'].values()), abs=0.01)
    assert cpu['cpu_s_per_sim_s_total'] == pytest.approx(
        cpu['cpu_s_total'] / summary['sim_time_s'], rel=1e-3
    )
    assert cpu['footholds_per_cpu_s'] == pytest.approx(
        summary['footholds'] / cpu['cpu_s_total'], rel=1e-3
    )
    assert summary['footholds'] > 0


def test_one_process_graphs_give_the_labels_of_three(datasets):
    assert datasets['d'] == datasets['a']  # same footholds, bit-identical slip labels
    cpu = datasets['summary_d']['cpu']
    assert set(cpu['cpu_s_per_sim_s']) == {COMPOSED_GRAPH[0], 'process_supervisor'}
    assert cpu['cpu_s'][COMPOSED_GRAPH[0]] > 0
