"""A graph launch description as a worker makes it, for tests of the graph commands."""

from __future__ import annotations

from pathlib import Path

from process_supervisor.graph import GraphLaunch
from process_supervisor.terrain_choice import TerrainFile


def launch(tmp_path: Path) -> GraphLaunch:
    """Worker s001-w0's third graph start on terrain t0 under tmp_path."""
    folder = tmp_path / 'terrains'
    terrain = TerrainFile('t0', folder / 't0.png', folder / 't0.json')
    return GraphLaunch(
        worker_id='s001-w0',
        worker_index=0,
        instance=3,
        domain_id=40,
        terrain=terrain,
        terrain_dir=tmp_path / 'terrains',
        seed=1234,
        graph_dir=tmp_path / 'g',
        status_file=tmp_path / 'g' / 'status.json',
        recordings_dir=tmp_path / 'rec' / 's001-w0',
    )
