"""Terrain id and extent from the terrain file, and the rim-fits check."""

from __future__ import annotations

import pytest

from foothold_sim.terrain import Terrain, save_terrain
from foothold_supervisor.errors import SupervisorConfigError
from foothold_supervisor.terrain_info import TerrainInfo, check_rim_fits, read_terrain_info


def test_reads_id_from_the_stem_and_half_extents(tmp_path):
    json_path = save_terrain(
        Terrain.flat(size_px=201, resolution_m=0.01, terrain_id='t_042'), tmp_path
    )
    for path in (json_path, json_path.with_suffix('.png')):
        info = read_terrain_info(path)
        assert info == TerrainInfo('t_042', pytest.approx(1.0), pytest.approx(1.0))


def test_empty_or_missing_terrain_file_is_a_config_error(tmp_path):
    with pytest.raises(SupervisorConfigError, match='terrain_file is empty'):
        read_terrain_info('')
    with pytest.raises(SupervisorConfigError, match='missing'):
        read_terrain_info(tmp_path / 'nothing.png')


def test_rim_must_fit_inside_the_edge_margin():
    check_rim_fits(TerrainInfo('big', 10.24, 10.24), 9.9, 0.2)
    with pytest.raises(SupervisorConfigError, match='does not fit'):
        check_rim_fits(TerrainInfo('small', 5.0, 5.0), 9.9, 0.2)
