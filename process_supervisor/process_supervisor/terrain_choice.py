"""Pick the terrain (and the seed) of every graph start: round-robin or seeded random."""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from process_supervisor.config import TerrainOrder
from process_supervisor.errors import InputError

# Seeds handed to the nodes stay in the signed 32-bit range every ROS parameter type accepts.
SEED_RANGE = 2**31


@dataclass(frozen=True)
class TerrainFile:
    """A terrain on disk: `<terrain_id>.png` heights and its `<terrain_id>.json` sidecar."""

    terrain_id: str
    png: Path
    sidecar: Path


@dataclass(frozen=True)
class TerrainPick:
    """One choice: which terrain, and the how-many-th pick of the campaign it was."""

    terrain: TerrainFile
    pick_index: int
    order: TerrainOrder


class TerrainChooser:
    """Shared by all workers, so round-robin spreads the workers over the terrains."""

    def __init__(
        self,
        terrains: Sequence[TerrainFile],
        order: TerrainOrder,
        *,
        seed: int,
        session: int = 1,
        start_index: int = 0,
    ) -> None:
        """start_index continues a resumed campaign's rotation; session varies the random one."""
        if not terrains:
            raise InputError('no terrains to choose from')
        self.terrains = tuple(sorted(terrains, key=lambda t: t.terrain_id))
        self.order = TerrainOrder(order)
        self._next_index = start_index
        # A string seed is hashed deterministically (random.seed with str uses sha512).
        self._rng = random.Random(f'terrain:{seed}:{session}')

    def choose(self) -> TerrainPick:
        """The terrain for the next graph start."""
        index = self._next_index
        self._next_index += 1
        if self.order is TerrainOrder.ROUND_ROBIN:
            terrain = self.terrains[index % len(self.terrains)]
        else:
            terrain = self._rng.choice(self.terrains)
        return TerrainPick(terrain=terrain, pick_index=index, order=self.order)


def graph_seed(campaign_seed: int, session: int, worker_index: int, instance: int) -> int:
    """Seed of one graph start: reproducible, and different across sessions of a campaign."""
    key = f'graph:{campaign_seed}:{session}:{worker_index}:{instance}'
    return random.Random(key).randrange(SEED_RANGE)


def run_terrain(
    terrains: Sequence[TerrainFile], order: TerrainOrder, seed: int, run_index: int
) -> TerrainFile:
    """Terrain of numbered run `run_index`: from (seed, index) alone, whoever runs it."""
    ordered = sorted(terrains, key=lambda t: t.terrain_id)
    if not ordered:
        raise InputError('no terrains to choose from')
    if TerrainOrder(order) is TerrainOrder.ROUND_ROBIN:
        return ordered[run_index % len(ordered)]
    return random.Random(f'run-terrain:{seed}:{run_index}').choice(ordered)
