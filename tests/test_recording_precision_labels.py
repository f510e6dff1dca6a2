"""The recording's float32 physics values give the dataset the labels of the full float64.

A real PyBullet walk on rough terrain is recorded twice from the same states: as the recorder
keeps it (format 4: float32 physics, float64 stamps) and at the messages' full float64
precision (format 3). The dataset rows built from both must have the same labels, filters,
failure causes and heavy slips, and patches and slips equal to the float32 rounding.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from foothold_learning.contract import HEAVY_SLIP_BOUNDARY_M
from foothold_learning.dataset.build_config import DatasetConfig
from foothold_learning.dataset.features import run_rows
from foothold_recorder.recording import RunRecorder, read_recording, write_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain
from foothold_sim.world import SimWorld
from foothold_testing.recorded_walk import record_walk

WALK_S = 40.0
SPEED_MPS = 0.05
EXACT = ('filter_flags', 'failure', 'failure_cause', 'has_foot_centre', 'foot_id', 'path_length')
# float32 keeps positions to 1 um at the terrain's +-2.6 m: slips and heights agree to that.
CLOSE_M = 5e-6


def walk_twice(world: SimWorld) -> tuple:
    """One walk, recorded as the recorder keeps it and at full precision."""
    terrain_id = world.terrain.terrain_id
    kept, full = RunRecorder(terrain_id, 'r'), RunRecorder(terrain_id, 'r', dtype=np.float64)
    record_walk(world, (kept, full), (-1.2, 0.0, 0.0), WALK_S, SPEED_MPS)
    return kept.finish('walked'), full.finish('walked')


@pytest.mark.slow
def test_float32_recording_gives_the_labels_of_the_float64_one(tmp_path: Path) -> None:
    terrain = generate_terrain(
        TerrainConfig(size_px=513, step_sigma_px=15.0), seed=8, terrain_id='rough'
    )
    with SimWorld(terrain) as world:
        kept, full = walk_twice(world)
    # What the file holds is what the recorder kept, not the full precision.
    again = read_recording(write_recording(tmp_path / 'run.json.gz', kept))
    assert again == kept and again != full
    assert len(kept.footholds) >= 30
    config = DatasetConfig()
    (rows_32, paths_32) = run_rows(again, terrain, config, 'r')
    (rows_64, paths_64) = run_rows(full, terrain, config, 'r')
    for name in EXACT:
        np.testing.assert_array_equal(rows_32[name], rows_64[name], err_msg=name)
    for name in ('slip_m', 'foot_slip_m', 'max_displacement_m', 'heightmap_raw_m'):
        np.testing.assert_allclose(rows_32[name], rows_64[name], rtol=0, atol=CLOSE_M)
    np.testing.assert_allclose(rows_32['heightmap'], rows_64['heightmap'], rtol=0, atol=1e-3)
    heavy_32 = np.nan_to_num(rows_32['foot_slip_m']) > HEAVY_SLIP_BOUNDARY_M
    heavy_64 = np.nan_to_num(rows_64['foot_slip_m']) > HEAVY_SLIP_BOUNDARY_M
    np.testing.assert_array_equal(heavy_32, heavy_64)
    np.testing.assert_array_equal(rows_32['touchdown_time_s'], rows_64['touchdown_time_s'])
    np.testing.assert_array_equal(paths_32['time_s'], paths_64['time_s'])
