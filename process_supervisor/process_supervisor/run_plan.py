"""Numbered runs of a `foothold collect --runs N --seed S` campaign, handed out in batches.

Run i's terrain and placements come from (S, i) alone (placements: the robot supervisor's
`runs` parameter), and its recording is named `run_r<i:06d>_<terrain>.json.gz`, so the set of
runs is the same whatever the number of workers, graph restarts or machine speed. A run is
done once its recording exists in any worker's folder of any session: resuming a campaign
finds them and hands out only the missing ones (docs/process_supervisor.md).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from foothold_msgs_py.run_files import RECORDING_SUFFIX, find_recordings, recording_of
from process_supervisor.campaign import Campaign
from process_supervisor.config import SupervisorConfig, TerrainOrder
from process_supervisor.errors import InputError
from process_supervisor.terrain_choice import TerrainFile, run_terrain

# Must match foothold_supervisor.run_list.run_label and the recorder's run_<label>_<terrain>.
RUN_LABEL_DIGITS = 6
# Recordings of recording format 3 (.json.gz) and of earlier ones (.json) both count.
_RECORDING_NAME = re.compile(rf'run_r(\d{{{RUN_LABEL_DIGITS}}})_(.+?)\.json(\.gz)?')


def run_label(index: int) -> str:
    """'r000042': the label the robot supervisor gives run 42."""
    return f'r{index:0{RUN_LABEL_DIGITS}d}'


def run_name(index: int, terrain_id: str) -> str:
    """`run_r<index>_<terrain>`: run `index`'s files are this plus their suffixes."""
    return f'run_{run_label(index)}_{terrain_id}'


def recording_name(index: int, terrain_id: str) -> str:
    """File name of run `index`'s finished recording."""
    return f'{run_name(index, terrain_id)}{RECORDING_SUFFIX}'


@dataclass(frozen=True)
class RunBatch:
    """Runs one graph does, all on its one terrain."""

    terrain: TerrainFile
    indices: tuple[int, ...]

    def as_parameter(self) -> str:
        """'0,3,6': the robot supervisor's `runs` parameter."""
        return ','.join(str(i) for i in self.indices)


class RunPlan:
    """Which numbered runs are done, claimed by a graph, or still to hand out."""

    def __init__(
        self,
        runs: int,
        seed: int,
        terrains: Sequence[TerrainFile],
        order: TerrainOrder,
        recordings_root: Path,
        runs_per_graph: int,
    ) -> None:
        """Runs 0..runs-1; completed ones are found under recordings_root/<worker>/."""
        self.runs = runs
        self.seed = seed
        self.terrains = list(terrains)
        self.order = TerrainOrder(order)
        self.recordings_root = Path(recordings_root)
        self.runs_per_graph = runs_per_graph
        self._claimed: set[int] = set()

    def terrain_of(self, index: int) -> TerrainFile:
        """Terrain of run `index`."""
        return run_terrain(self.terrains, self.order, self.seed, index)

    def completed(self) -> set[int]:
        """Indices whose recording exists (a recording is complete under its final name)."""
        done = set()
        for folder in (p for p in self.recordings_root.glob('*') if p.is_dir()):
            for path in find_recordings(folder, 'run_r*'):
                self._add_done(path, done)
        return done

    def _add_done(self, path: Path, done: set[int]) -> None:
        """Add the run a recording file is of, if it is one of this plan's."""
        match = _RECORDING_NAME.fullmatch(path.name)
        if match is None:
            return
        index = int(match.group(1))
        if index < self.runs and match.group(2) == self.terrain_of(index).terrain_id:
            done.add(index)

    def claim(self) -> RunBatch | None:
        """The next batch: the lowest run not done or claimed, and more on its terrain."""
        done = self.completed()
        pending = [i for i in range(self.runs) if i not in done and i not in self._claimed]
        if not pending:
            return None
        terrain = self.terrain_of(pending[0])
        same = [i for i in pending if self.terrain_of(i).terrain_id == terrain.terrain_id]
        batch = RunBatch(terrain, tuple(same[: self.runs_per_graph]))
        self._claimed.update(batch.indices)
        return batch

    def release(self, batch: RunBatch) -> None:
        """The batch's graph is gone: runs it did not finish can be claimed again."""
        self._claimed.difference_update(batch.indices)

    def batch_done(self, batch: RunBatch, recordings_dir: Path) -> bool:
        """True once every run of the batch has its recording in `recordings_dir`."""
        name = batch.terrain.terrain_id
        return all(recording_of(recordings_dir, run_name(i, name)) for i in batch.indices)


def earlier_numbered_seed(campaign: Campaign) -> int | None:
    """Seed of the numbered runs of an earlier session of this campaign (None: there were none)."""
    for event in campaign.previous_events():
        config = event.get('config') if event.get('event') == 'session_start' else None
        if isinstance(config, dict) and config.get('runs') is not None:
            return int(config['seed'])
    return None


def numbered_runs_seed(
    config: SupervisorConfig, campaign: Campaign, *, given: bool
) -> SupervisorConfig:
    """Resume numbered runs with the campaign's seed; refuse another one (it would mix sets)."""
    if config.runs is None:
        return config
    earlier = earlier_numbered_seed(campaign)
    if earlier is None or earlier == config.seed:
        return config
    if given:
        raise InputError(
            f'{campaign.folder} holds numbered runs of seed {earlier}; resume with --seed'
            f' {earlier} (or no --seed), or pass a new --out folder for seed {config.seed}'
        )
    return replace(config, seed=earlier)
