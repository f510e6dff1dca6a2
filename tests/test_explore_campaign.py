"""Exploration in real campaigns: `foothold collect --explore-radius-m R --runs N --seed S`.

Real graphs in lockstep on a small generated terrain. Campaign A explores with one worker,
B the same runs with two workers and a graph per run: their labels, nominal and commanded
targets must be equal. Campaign C, the same seed without exploration, walks the nominal
footholds (commanded = nominal) and gives other labels than A.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from foothold_msgs_py.run_files import is_recording
from foothold_recorder.recording import read_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.graph_launches import launch
from foothold_testing.short_runs import TERRAIN_SIZE_PX, ShortRuns, collect_argv, labels
from process_supervisor.cli import main as collect_main
from process_supervisor.graph import ros_graph_commands

# Domains of this test only (graph harness 100-199, collect faults 210+).
DOMAIN_ID_BASE = 204
RUNS = 2
SEED = 7
RADIUS_M = 0.06


def collect(terrains: Path, out: Path, *extra: str) -> None:
    """One `foothold collect` session; it must end with every worker done (exit 0)."""
    argv = collect_argv(terrains, out, DOMAIN_ID_BASE, '--runs', str(RUNS), '--seed', str(SEED))
    assert collect_main([*argv, *extra], graph_builder=ShortRuns()) == 0


def targets(campaign: Path) -> dict[tuple[str, int], tuple]:
    """(run, foothold index) -> (nominal, commanded) of every foothold that has them."""
    out = {}
    for path in sorted(p for p in campaign.glob('recordings/**/*') if is_recording(p.name)):
        recording = read_recording(path)
        for f in recording.footholds:
            if f.commanded_target is not None:
                out[(recording.meta.run_id, f.index)] = (
                    tuple(f.nominal_target),
                    tuple(f.commanded_target),
                )
    return out


@pytest.fixture(scope='module')
def campaigns(tmp_path_factory) -> dict[str, dict]:
    root = tmp_path_factory.mktemp('explore')
    terrains = root / 'terrains'
    save_terrain(generate_terrain(TerrainConfig(size_px=TERRAIN_SIZE_PX), seed=11), terrains)
    explore = ('--explore-radius-m', str(RADIUS_M))
    collect(terrains, root / 'a', *explore)
    collect(terrains, root / 'b', *explore, '--workers', '2', '--runs-per-graph', '1')
    collect(terrains, root / 'c')
    return {
        name: {'labels': labels(root / name, terrains), 'targets': targets(root / name)}
        for name in 'abc'
    }


def test_exploration_is_reproducible_whatever_the_workers(campaigns):
    a, b = campaigns['a'], campaigns['b']
    assert len(a['labels']) >= 4 * RUNS
    assert a['labels'] == b['labels']
    assert a['targets'] == b['targets'] and len(a['targets']) >= 2 * RUNS


def test_explored_footholds_are_within_the_radius_and_nominal_ones_are_not_moved(campaigns):
    moved = [np.hypot(c[0] - n[0], c[1] - n[1]) for n, c in campaigns['a']['targets'].values()]
    assert max(moved) <= RADIUS_M + 1e-9
    assert sum(m > 0 for m in moved) >= len(moved) // 2  # most swings go off the nominal
    nominal = campaigns['c']['targets'].values()
    assert nominal and all(n == c for n, c in nominal)
    assert campaigns['a']['labels'] != campaigns['c']['labels']


def test_a_nominal_campaign_passes_the_simulator_no_exploration_parameter(tmp_path):
    def simulator_argv(radius_m: float) -> tuple[str, ...]:
        spec = dataclasses.replace(launch(tmp_path), explore_radius_m=radius_m)
        return next(c.argv for c in ros_graph_commands(spec) if c.name == 'simulator')

    assert simulator_argv(0.0) == next(
        c.argv for c in ros_graph_commands(launch(tmp_path)) if c.name == 'simulator'
    )
    assert not any('explore_radius_m' in a for a in simulator_argv(0.0))
    assert 'explore_radius_m:=0.06' in simulator_argv(0.06)
