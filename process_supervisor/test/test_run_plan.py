"""Numbered runs: terrain from (seed, index), batches per graph, done runs found on disk."""

from __future__ import annotations

from pathlib import Path

import pytest

from process_supervisor.campaign import Campaign
from process_supervisor.config import SupervisorConfig, TerrainOrder
from process_supervisor.errors import InputError
from process_supervisor.run_plan import RunPlan, numbered_runs_seed, recording_name
from process_supervisor.terrain_choice import TerrainFile, run_terrain

TERRAINS = [TerrainFile(name, Path(f'{name}.png'), Path(f'{name}.json')) for name in 'cab']


def plan(
    root: Path, runs: int = 7, order: TerrainOrder = TerrainOrder.ROUND_ROBIN, per_graph: int = 2
) -> RunPlan:
    return RunPlan(runs, 5, TERRAINS, order, root, per_graph)


def record(root: Path, worker: str, index: int, plan_: RunPlan) -> None:
    """Write a finished recording of run `index` into a worker's folder."""
    folder = root / worker
    folder.mkdir(parents=True, exist_ok=True)
    (folder / recording_name(index, plan_.terrain_of(index).terrain_id)).write_text('{}')


def test_run_terrain_depends_on_seed_and_index_only() -> None:
    assert [
        run_terrain(TERRAINS, TerrainOrder.ROUND_ROBIN, 1, i).terrain_id for i in range(4)
    ] == list('abca')
    random = [run_terrain(TERRAINS, TerrainOrder.RANDOM, 1, i).terrain_id for i in range(30)]
    assert random == [
        run_terrain(list(reversed(TERRAINS)), TerrainOrder.RANDOM, 1, i).terrain_id
        for i in range(30)
    ]
    assert random != [
        run_terrain(TERRAINS, TerrainOrder.RANDOM, 2, i).terrain_id for i in range(30)
    ]


def test_batches_hold_one_terrain_and_never_overlap(tmp_path: Path) -> None:
    runs = plan(tmp_path)
    first, second = runs.claim(), runs.claim()
    assert (first.terrain.terrain_id, first.indices) == ('a', (0, 3))
    assert (second.terrain.terrain_id, second.indices) == ('b', (1, 4))
    assert first.as_parameter() == '0,3'


def test_done_runs_are_found_in_any_worker_folder_and_unfinished_ones_come_back(
    tmp_path: Path,
) -> None:
    runs = plan(tmp_path)
    batch = runs.claim()
    record(tmp_path, 's001-w1', 0, runs)
    assert not runs.batch_done(batch, tmp_path / 's001-w1')  # run 3 is missing
    runs.release(batch)
    assert runs.completed() == {0}
    # Run 0 is done: terrain a's batch is now (3, 6).
    assert [runs.claim().indices for _ in range(3)] == [(1, 4), (2, 5), (3, 6)]
    record(tmp_path, 's002-w0', 3, runs)
    (tmp_path / 's002-w0' / 'run_r000001_c.json').write_text('{}')  # wrong terrain for 1
    assert runs.completed() == {0, 3}


def test_all_done_means_no_more_batches(tmp_path: Path) -> None:
    runs = plan(tmp_path, runs=2)
    for index in range(2):
        record(tmp_path, 's001-w0', index, runs)
    assert runs.claim() is None


def test_a_resumed_campaign_keeps_its_numbered_runs_seed(tmp_path: Path) -> None:
    with Campaign.open(tmp_path / 'c', argv=['x']) as campaign:
        campaign.events.emit('session_start', config=SupervisorConfig(runs=4, seed=3).to_json())
    with Campaign.open(tmp_path / 'c', argv=['x']) as campaign:
        resumed = numbered_runs_seed(SupervisorConfig(runs=6, seed=99), campaign, given=False)
        assert resumed.seed == 3
        with pytest.raises(InputError, match='resume with --seed 3'):
            numbered_runs_seed(SupervisorConfig(runs=6, seed=99), campaign, given=True)
