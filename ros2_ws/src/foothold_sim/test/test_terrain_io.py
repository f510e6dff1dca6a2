"""Terrain files: round trip, no overwrite, and every refusal of the loader."""

from __future__ import annotations

import hashlib
import json

import cv2
import numpy as np
import pytest

from foothold_sim.errors import TerrainExistsError, TerrainFormatError
from foothold_sim.terrain import (
    Terrain,
    TerrainConfig,
    generate_terrain,
    load_terrain,
    save_terrain,
)


@pytest.fixture
def saved(tmp_path):
    terrain = generate_terrain(TerrainConfig(size_px=129), seed=4, terrain_id='terrain_007')
    return terrain, save_terrain(terrain, tmp_path)


def _rewrite_json(path, **changes):
    meta = json.loads(path.read_text())
    meta.update(changes)
    path.write_text(json.dumps(meta))


def test_round_trip_is_exact_for_generated_terrains(saved, tmp_path):
    terrain, json_path = saved
    assert json_path == tmp_path / 'terrain_007.json'
    for path in (json_path, tmp_path / 'terrain_007.png'):
        loaded = load_terrain(path)
        assert np.array_equal(loaded.heights_m, terrain.heights_m)
        assert loaded.terrain_id == 'terrain_007'
        assert loaded.seed == 4
        assert loaded.config == terrain.config
        assert loaded.resolution_m == terrain.resolution_m
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        'terrain_007.json',
        'terrain_007.png',
        'terrain_007_preview.png',
    ]


def test_round_trip_of_arbitrary_heights_is_within_one_count(tmp_path):
    rng = np.random.default_rng(0)
    heights = rng.uniform(-0.01, 0.05, (40, 60)).astype(np.float32)
    save_terrain(Terrain('odd', heights, resolution_m=0.02), tmp_path)
    loaded = load_terrain(tmp_path / 'odd.json')
    assert loaded.shape_px == (40, 60)
    assert np.max(np.abs(loaded.heights_m - heights)) <= 0.06 / 65535
    assert loaded.config is None


def test_flat_terrain_round_trip(tmp_path):
    save_terrain(Terrain.flat(33, height_m=0.01), tmp_path)
    assert np.all(load_terrain(tmp_path / 'flat.png').heights_m == np.float32(0.01))


def test_sidecar_documents_format_and_formulas(saved):
    meta = json.loads(saved[1].read_text())
    assert meta['format'] == 'foothold_terrain'
    assert meta['format_version'] == 1
    assert (meta['width_px'], meta['height_px']) == (129, 129)
    assert meta['height_encoding']['formula'] == (
        'height_m = offset_m + scale_m_per_count * pixel_value'
    )
    assert meta['world_frame']['x_formula'] == 'x_m = (col - (width_px - 1) / 2) * resolution_m'
    assert meta['generator']['params']['max_height_m'] == 0.06
    png = saved[1].with_suffix('.png').read_bytes()
    assert meta['png_sha256'] == hashlib.sha256(png).hexdigest()


def test_writer_refuses_to_overwrite(saved, tmp_path):
    terrain, json_path = saved
    before = json_path.read_bytes()
    with pytest.raises(TerrainExistsError, match='refusing to overwrite'):
        save_terrain(terrain, tmp_path)
    assert json_path.read_bytes() == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith('.')]  # no temp files left


def test_missing_sidecar(saved):
    saved[1].unlink()
    with pytest.raises(TerrainFormatError, match='sidecar .*terrain_007.json is missing'):
        load_terrain(saved[1].with_suffix('.png'))


def test_preview_image_is_refused_with_a_hint(saved, tmp_path):
    with pytest.raises(TerrainFormatError, match='looks like a preview image'):
        load_terrain(tmp_path / 'terrain_007_preview.png')


def test_wrong_extension(tmp_path):
    with pytest.raises(TerrainFormatError, match='not by a ".tif" file'):
        load_terrain(tmp_path / 'terrain.tif')


def test_malformed_json(saved):
    saved[1].write_text('{"format": "foothold_terrain", ')
    with pytest.raises(TerrainFormatError, match='is not valid JSON'):
        load_terrain(saved[1])


def test_bad_format_name(saved):
    _rewrite_json(saved[1], format='gazebo_heightmap')
    with pytest.raises(TerrainFormatError, match="format is 'gazebo_heightmap'"):
        load_terrain(saved[1])


def test_unsupported_version(saved):
    _rewrite_json(saved[1], format_version=99)
    with pytest.raises(TerrainFormatError, match='format_version 99 is not supported'):
        load_terrain(saved[1])


def test_missing_keys(saved):
    meta = json.loads(saved[1].read_text())
    del meta['resolution_m']
    saved[1].write_text(json.dumps(meta))
    with pytest.raises(TerrainFormatError, match=r"missing keys \['resolution_m'\]"):
        load_terrain(saved[1])


def test_checksum_mismatch(saved):
    png_path = saved[1].with_suffix('.png')
    counts = cv2.imread(str(png_path), cv2.IMREAD_UNCHANGED)
    counts[0, 0] ^= 1
    cv2.imwrite(str(png_path), counts)
    with pytest.raises(TerrainFormatError, match='does not match .* changed or corrupted'):
        load_terrain(saved[1])


def test_shape_mismatch(saved):
    _rewrite_json(saved[1], width_px=130)
    with pytest.raises(TerrainFormatError, match='129 x 129 px .* says 129 x 130'):
        load_terrain(saved[1])


def test_eight_bit_png_is_refused(saved):
    png_path = saved[1].with_suffix('.png')
    ok, data = cv2.imencode('.png', np.zeros((129, 129), np.uint8))
    assert ok
    png_path.write_bytes(data.tobytes())
    _rewrite_json(saved[1], png_sha256=hashlib.sha256(data.tobytes()).hexdigest())
    with pytest.raises(TerrainFormatError, match='expected a single-channel 16-bit PNG'):
        load_terrain(saved[1])


def test_missing_image(saved):
    saved[1].with_suffix('.png').unlink()
    with pytest.raises(TerrainFormatError, match=r'terrain image .*terrain_007.png .* missing'):
        load_terrain(saved[1])
