"""dataset build names each terrain's family and level; thesis patches stay bit for bit."""

from __future__ import annotations

import hashlib
from pathlib import Path

import h5py
import numpy as np

from foothold_learning.dataset import build_dataset
from foothold_recorder.recording import default_filename, write_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_sim.terrain_families import make_family
from foothold_testing.synthetic_recordings import synthetic_recording

# sha256 of /footholds/heightmap and /footholds/heightmap_raw_m of the thesis build below,
# computed with the builder and normaliser before the terrain families existed.
THESIS_PATCHES_SHA256 = 'fe9210edcb62391d77acf5dd5f2b3cae0edc454f176abe385fd0ecaee4b73763'
PATCH_COLUMNS = ('footholds/heightmap', 'footholds/heightmap_raw_m')


def _recordings(root: Path, terrain, runs: int, rng: np.random.Generator) -> None:
    """`runs` synthetic walks on `terrain`, written into root/rec."""
    (root / 'rec').mkdir(parents=True, exist_ok=True)
    for r in range(runs):
        recording = synthetic_recording(
            terrain.terrain_id,
            f'{terrain.terrain_id}-run-{r}',
            f'2024-05-01T12:00:0{r}.000+00:00',
            40,
            rng,
            start_xy=(-0.6, -0.5 + 0.25 * r),
            yaw_rad=0.3 * r,
            terrain=terrain,
        )
        write_recording(root / 'rec' / default_filename(recording.meta), recording)


def _patch_digest(path: Path) -> str:
    digest = hashlib.sha256()
    with h5py.File(path, 'r') as h5:
        for name in PATCH_COLUMNS:
            digest.update(name.encode())
            digest.update(np.ascontiguousarray(h5[name][()]).tobytes())
    return digest.hexdigest()


def test_build_names_family_and_level_per_terrain(tmp_path):
    config = TerrainConfig(size_px=301)
    stones = generate_terrain(config, 3, 'stones_a', family=make_family('stones', 3))
    gaps = generate_terrain(config, 4, 'gaps_a', family=make_family('gaps', 2))
    thesis = generate_terrain(config, 5, 'thesis_a')
    rng = np.random.default_rng(1)
    for terrain in (stones, gaps, thesis):
        save_terrain(terrain, tmp_path / 'terrains')
        _recordings(tmp_path, terrain, 2, rng)
    report = build_dataset([tmp_path / 'rec'], tmp_path / 'terrains', tmp_path / 'd.h5')
    assert report.terrains['stones_a']['level'] == 'stones L3 gap 6 cm'
    assert report.terrains['gaps_a']['level'] == 'gaps L2 4 cm wide'
    assert report.terrains['thesis_a']['level'] == 'slope 0 deg, thesis steps'
    assert report.terrains['stones_a']['footholds'] == 80
    summary = report.summary()
    assert '  stones L3 gap 6 cm: 1 terrains, 80 footholds' in summary
    assert '  slope 0 deg, thesis steps: 1 terrains, 80 footholds' in summary
    with h5py.File(tmp_path / 'd.h5', 'r') as h5:  # stored with the build report too
        assert 'stones L3 gap 6 cm' in h5['build_reports'].asstr()[0]


def test_thesis_dataset_patches_are_bit_identical_to_before_families(tmp_path):
    terrain = generate_terrain(TerrainConfig(size_px=301), seed=11, terrain_id='t_a')
    save_terrain(terrain, tmp_path / 'terrains')
    _recordings(tmp_path, terrain, 2, np.random.default_rng(42))
    build_dataset([tmp_path / 'rec'], tmp_path / 'terrains', tmp_path / 'd.h5')
    assert _patch_digest(tmp_path / 'd.h5') == THESIS_PATCHES_SHA256
