"""Reproducible campaigns: `foothold collect --runs N --seed S` gives the same footholds.

Real graphs (simulator, robot supervisor, recorder) in lockstep on a small generated terrain.
Campaign A: one worker doing all runs in one graph. Campaign B, same seed: two workers, one
run per graph, in two sessions (the second resumes it and extends --runs), so runs land on
other workers, after other runs and after graph restarts. Both datasets (`foothold dataset
build`) must have equal labels; campaign C, another seed, must not.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path

import h5py
import pytest

from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from process_supervisor.cli import main as collect_main
from process_supervisor.graph import RosGraph
from process_supervisor.process_group import Command
from process_supervisor.terrains import check_supervisor_rules

# Domains of this test only (faults 210+, graph harness 100-199, campaigns 40+, soak 80+).
DOMAIN_ID_BASE = 216
TERRAIN_SIZE_PX = 513  # 5.12 m, so the rim shrinks with it
# Short forced runs: the crawl does not cover 1 m in 3 s, so each run ends with no_movement
# 2 s (settle) + 3 s of sim time after its start, with 5-8 footholds.
SHORT_RUNS = (
    '-p',
    'rim_diameter_m:=3.0',
    '-p',
    'no_movement_timeout_s:=3.0',
    '-p',
    'no_movement_distance_m:=1.0',
)
RUNS = 4
SEED, OTHER_SEED = 7, 8


class ShortRuns(RosGraph):
    """The real graph with short runs on the small terrain."""

    def __call__(self, launch):
        return [
            Command(c.name, c.argv + SHORT_RUNS) if c.name == 'robot_supervisor' else c
            for c in super().__call__(launch)
        ]

    def check_terrain(self, terrain) -> None:
        check_supervisor_rules(terrain, rim_diameter_m=3.0)


def collect(terrains: Path, out: Path, *extra: str) -> None:
    """One `foothold collect` session; it must end with every worker done (exit 0)."""
    argv = [
        'collect',
        '--terrains',
        str(terrains),
        '--out',
        str(out),
        '--domain-id-base',
        str(DOMAIN_ID_BASE),
        '--max-graph-lifetime',
        'off',
        *extra,
    ]
    assert collect_main(argv, graph_builder=ShortRuns()) == 0


def labels(campaign: Path, terrains: Path) -> dict[tuple[str, int], tuple[float, float]]:
    """(run, foothold index) -> (foot_slip_m, slip_m) of the dataset `foothold dataset build`
    makes: the ball-centre (default) and the contact-point label."""
    out = campaign.parent / f'{campaign.name}.h5'
    subprocess.run(
        [
            'foothold',
            'dataset',
            'build',
            str(campaign / 'recordings'),
            '--terrains',
            str(terrains),
            '--out',
            str(out),
            '--no-progress',
        ],
        check=True,
        capture_output=True,
    )
    with h5py.File(out, 'r') as h5:
        rows = h5['footholds']
        runs = [r.decode() if isinstance(r, bytes) else str(r) for r in rows['run_id'][()]]
        keys = [(run.split('@')[0], int(i)) for run, i in zip(runs, rows['foothold_index'][()])]
        both = zip(rows['foot_slip_m'][()].tolist(), rows['slip_m'][()].tolist())
        return dict(zip(keys, both))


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
    return {name: labels(root / name, terrains) for name in 'abc'} | {
        's002': {p.name for p in (root / 'b').glob('recordings/s002-*/*.json')},
        'summary_a': json.loads((root / 'a' / 'summary.json').read_text()),
    }


def test_same_seed_gives_equal_labels_whatever_the_workers_and_restarts(datasets):
    a, b = datasets['a'], datasets['b']
    assert {run for run, _ in a} == {f'run_r{i:06d}_terrain_000' for i in range(RUNS)}
    assert len(a) >= 4 * RUNS
    assert a == b  # same footholds, bit-identical labels (ball centre and contact point)
    assert all(math.isfinite(label) for pair in a.values() for label in pair)
    assert datasets['s002'] == {'run_r000002_terrain_000.json', 'run_r000003_terrain_000.json'}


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
