"""walk-eval's level column names a family terrain's family and level, read from its sidecar."""

from __future__ import annotations

from foothold_learning.closed_loop.walk_eval import make_specs
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_sim.terrain_families import make_family


def test_level_column_says_family_and_level_and_thesis_keeps_its_label(tmp_path):
    config = TerrainConfig(size_px=401)
    stones = save_terrain(
        generate_terrain(config, 1, 'stones_a', family=make_family('stones', 3)), tmp_path
    )
    stairs = save_terrain(
        generate_terrain(config, 2, 'stairs_a', family=make_family('stairs', 5)), tmp_path
    )
    thesis = save_terrain(generate_terrain(config, 3, 'thesis_a'), tmp_path)
    specs = make_specs([stones, stairs, thesis], runs_per_terrain=1, set_seed=0)
    assert [s.level for s in specs] == [
        'stones L3 gap 6 cm',
        'stairs L5 10 cm steps',
        'slope 0 deg, thesis steps',
    ]
