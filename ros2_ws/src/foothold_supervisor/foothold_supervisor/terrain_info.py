"""What the supervisor needs from the terrain file: its id and its extent in the world frame."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from foothold_supervisor.errors import SupervisorConfigError


@dataclass(frozen=True)
class TerrainInfo:
    """Terrain id (the file stem) and half extents (m) of the terrain around the origin."""

    terrain_id: str
    half_extent_x_m: float
    half_extent_y_m: float


def read_terrain_info(path: str | os.PathLike) -> TerrainInfo:
    """Load and validate the terrain with foothold_sim's loader; keep only id and extent."""
    from foothold_sim.errors import FootholdSimError
    from foothold_sim.terrain import load_terrain

    if not str(path):
        raise SupervisorConfigError(
            'terrain_file is empty; pass the terrain the simulator loaded, for example '
            '--ros-args -p terrain_file:=terrains/terrain_003.png'
        )
    try:
        terrain = load_terrain(path)
    except FootholdSimError as err:
        raise SupervisorConfigError(f'cannot use terrain_file {path}: {err}') from err
    x_min, x_max, y_min, y_max = terrain.extent_m
    return TerrainInfo(
        terrain_id=Path(path).stem,
        half_extent_x_m=0.5 * (x_max - x_min),
        half_extent_y_m=0.5 * (y_max - y_min),
    )


def check_rim_fits(info: TerrainInfo, rim_diameter_m: float, edge_margin_m: float) -> None:
    """Refuse a rim that starts runs inside the edge margin (every run would end at once)."""
    limit_m = min(info.half_extent_x_m, info.half_extent_y_m) - edge_margin_m
    if 0.5 * rim_diameter_m >= limit_m:
        raise SupervisorConfigError(
            f'rim_diameter_m={rim_diameter_m} does not fit terrain {info.terrain_id}: its '
            f'radius must be < {limit_m:.3f} m (half extent minus edge_margin_m). Use a larger '
            'terrain or a smaller rim.'
        )
