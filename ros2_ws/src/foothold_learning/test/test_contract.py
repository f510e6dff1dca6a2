"""The patch contract: a dataset patch equals the scorer's patch for the same point and heading."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from foothold_learning import contract
from foothold_learning.dataset import build_dataset
from foothold_learning.maps.terrain_scores import extract_patches as scorer_patches
from foothold_recorder.recording import default_filename, write_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain, load_terrain, save_terrain
from foothold_testing.synthetic_recordings import synthetic_recording

FLOAT32_M = 1e-6  # the dataset stores float32 metres; the scorer samples in float64


@pytest.fixture(scope='module')
def built(tmp_path_factory) -> tuple[Path, object]:
    """A real dataset file of two turned runs on a generated terrain, and that terrain."""
    root = tmp_path_factory.mktemp('contract')
    terrain = generate_terrain(TerrainConfig(size_px=201), seed=3, terrain_id='t_c')
    terrain = load_terrain(save_terrain(terrain, root / 'terrains'))
    rng = np.random.default_rng(5)
    for r, yaw in enumerate((0.4, -2.2)):
        rec = synthetic_recording(
            't_c',
            f'run-{r}',
            f'2024-05-01T12:00:0{r}.000+00:00',
            16,
            rng,
            start_xy=(-0.3, 0.2 * r - 0.1),
            yaw_rad=yaw,
            terrain=terrain,
        )
        write_recording(root / default_filename(rec.meta), rec)
    build_dataset([root], root / 'terrains', root / 'd.h5')
    return root / 'd.h5', terrain


@pytest.mark.slow
def test_dataset_patch_equals_contract_and_scorer_patch(built) -> None:
    path, terrain = built
    with h5py.File(path, 'r') as h5:
        group = h5['footholds']
        stored, raw = group['heightmap'][()], group['heightmap_raw_m'][()]
        centre, yaw = group['patch_centre_m'][()][:, :2], group['patch_heading_rad'][()]
    planner = contract.patches_for_points(terrain.heights_m, centre, yaw, terrain.resolution_m)
    np.testing.assert_array_equal(planner.heightmap, stored)
    np.testing.assert_array_equal(planner.heightmap_raw_m, raw)
    assert planner.inside.all()
    rows, cols = terrain.world_to_pixel(centre[:, 0], centre[:, 1])
    for k in range(len(yaw)):  # the score map samples one heading at pixel centres
        patch = scorer_patches(terrain.heights_m, np.array([[rows[k], cols[k]]]), yaw[k])
        np.testing.assert_allclose(patch[0], raw[k], atol=FLOAT32_M, rtol=0)


def test_patch_orientation_centre_and_edges() -> None:
    heights = np.zeros((41, 41))
    heights[20, 25] = 1.0  # 5 px along +x from the centre pixel (world origin)
    ahead = contract.patches_for_points(heights, [[0.0, 0.0]], 0.0).heightmap_raw_m[0]
    assert ahead[contract.CENTRE_PX, contract.CENTRE_PX + 5] == 1.0
    left = contract.patches_for_points(heights, [[0.0, 0.0]], -np.pi / 2).heightmap_raw_m[0]
    assert left[contract.CENTRE_PX + 5, contract.CENTRE_PX] == pytest.approx(1.0)
    edge = contract.patches_for_points(heights, [[0.15, 0.0]], 0.0)
    assert not edge.inside[0] and np.isfinite(edge.heightmap_raw_m).all()
    nan = contract.extract_patches(heights, 0.01, [[0.15, 0.0]], 0.0, edge=contract.EDGE_NAN)
    assert np.isnan(nan).any()


def test_normaliser_and_slip_boundary() -> None:
    raw = np.full((1, 20, 20), 0.1)
    raw[0, 0, 0] = 0.16
    x = contract.normalise_patches(raw)
    assert x[0, 10, 10] == 0.5 and x[0, 0, 0] == pytest.approx(1.0)
    assert contract.is_heavy_slip(np.array([0.02, 0.0201])).tolist() == [False, True]
    assert contract.heavy_slip_rate(np.array([0.01, 0.03, np.nan])) == 0.5
