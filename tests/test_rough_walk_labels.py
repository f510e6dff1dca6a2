"""The simulated robot on rough terrain, recorded and labelled by the product's own path.

SimWorld -> QuadrupedState fields (state_message) -> RunRecorder -> recording JSON -> dataset
builder: both slip labels come from the patch-and-label contract. Replaces the simulator's own
foothold tracker (a second slip definition) that this test used to pin.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from foothold_learning.contract import HEAVY_SLIP_BOUNDARY_M, heavy_slip_rate
from foothold_learning.dataset import build_dataset
from foothold_learning.dataset.reader import load_dataset
from foothold_recorder.recording import RunRecorder, default_filename, write_recording
from foothold_recorder.terrain_binding import terrain_binding
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_sim.world import SimWorld
from foothold_testing.recorded_walk import record_walk

WALK_S = 60.0
SPEED_MPS = 0.05


def walk_and_record(
    world: SimWorld, x: float, y: float, yaw: float, run_id: str, terrain_dir: Path
):
    """Walk WALK_S from (x, y, yaw) and record every state as the recorder node would."""
    recorder = RunRecorder(
        world.terrain.terrain_id,
        run_id,
        terrain=terrain_binding(terrain_dir, world.terrain.terrain_id),
    )
    record_walk(world, (recorder,), (x, y, yaw), WALK_S, SPEED_MPS)
    return recorder.finish('walked')


@pytest.mark.slow
def test_rough_terrain_footholds_slip_under_both_labels(tmp_path: Path, record_property):
    # Steps in smaller patches than the default: more edges, so more slips per minute.
    terrain = generate_terrain(
        TerrainConfig(size_px=513, step_sigma_px=15.0), seed=8, terrain_id='rough'
    )
    save_terrain(terrain, tmp_path / 'terrains')
    (tmp_path / 'rec').mkdir()
    with SimWorld(terrain) as world:
        for start_y, yaw in ((-0.6, 0.0), (0.6, math.pi)):
            recording = walk_and_record(
                world, -1.3 * math.cos(yaw), start_y, yaw, f'walk_{yaw:.1f}', tmp_path / 'terrains'
            )
            assert all(f.foot_centre is not None for f in recording.footholds)
            write_recording(tmp_path / 'rec' / default_filename(recording.meta), recording)
    report = build_dataset([tmp_path / 'rec'], tmp_path / 'terrains', tmp_path / 'd.h5')
    foot = load_dataset(tmp_path / 'd.h5', 'foot')
    contact = load_dataset(tmp_path / 'd.h5', 'contact')
    contact_rate = heavy_slip_rate(contact.slip_m, HEAVY_SLIP_BOUNDARY_M)
    foot_rate = heavy_slip_rate(foot.slip_m, HEAVY_SLIP_BOUNDARY_M)
    record_property('footholds', len(foot))
    record_property('heavy_rate_contact', contact_rate)
    record_property('heavy_rate_foot', foot_rate)
    print(report.summary())
    print(
        f'{len(foot)} footholds, heavy slip > 2 cm: ball centre {100 * foot_rate:.1f} %, '
        f'contact point {100 * contact_rate:.1f} %; median ball '
        f'{1000 * np.nanmedian(foot.slip_m):.1f} mm, contact '
        f'{1000 * np.nanmedian(contact.slip_m):.1f} mm'
    )
    assert len(foot) >= 60 and foot.rows_dropped == 0
    assert report.inputs_read == 2 and not report.warnings  # bound to the terrain on disk
    assert 0.0 < contact_rate < 0.25
    assert foot_rate < 0.25
