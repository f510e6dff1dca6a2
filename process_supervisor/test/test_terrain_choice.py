"""Terrain choice: round-robin across workers, seeded random, seeds per graph start."""

from __future__ import annotations

from pathlib import Path

from process_supervisor.config import TerrainOrder
from process_supervisor.terrain_choice import TerrainChooser, TerrainFile, graph_seed

TERRAINS = [TerrainFile(name, Path(f'{name}.png'), Path(f'{name}.json')) for name in 'cab']


def picks(chooser: TerrainChooser, count: int) -> list[str]:
    """Ids of the next count picks."""
    return [chooser.choose().terrain.terrain_id for _ in range(count)]


def test_round_robin_cycles_in_sorted_order_and_resumes() -> None:
    """Round-robin goes a, b, c, a ...; a resumed campaign continues where it stopped."""
    assert picks(TerrainChooser(TERRAINS, TerrainOrder.ROUND_ROBIN, seed=1), 4) == list('abca')
    resumed = TerrainChooser(TERRAINS, TerrainOrder.ROUND_ROBIN, seed=1, start_index=4)
    assert picks(resumed, 2) == list('bc')


def test_random_is_reproducible_per_seed_and_session() -> None:
    """Same seed and session: same sequence; another session: another one."""

    def sequence(seed: int, session: int) -> list[str]:
        return picks(TerrainChooser(TERRAINS, TerrainOrder.RANDOM, seed=seed, session=session), 30)

    assert sequence(5, 1) == sequence(5, 1)
    assert sequence(5, 1) != sequence(5, 2)
    assert sequence(5, 1) != sequence(6, 1)
    assert set(sequence(5, 1)) == set('abc')


def test_pick_records_its_index_and_order() -> None:
    """Every pick carries what gets logged."""
    chooser = TerrainChooser(TERRAINS, TerrainOrder.RANDOM, seed=1)
    chooser.choose()
    pick = chooser.choose()
    assert pick.pick_index == 1 and pick.order is TerrainOrder.RANDOM


def test_graph_seeds_differ_per_start_and_session() -> None:
    """Seeds are reproducible, different per worker, start and session, in int32 range."""
    seeds = {graph_seed(1, s, w, i) for s in (1, 2) for w in range(3) for i in range(1, 5)}
    assert len(seeds) == 24 and all(0 <= s < 2**31 for s in seeds)
    assert graph_seed(1, 1, 0, 1) == graph_seed(1, 1, 0, 1)
