"""Terrain generation and the world<->pixel convention (docs/architecture.md)."""

from __future__ import annotations

import numpy as np
import pytest

from foothold_sim.errors import TerrainConfigError
from foothold_sim.terrain import Terrain, TerrainConfig, generate_terrain

SMALL = TerrainConfig(size_px=257)


def test_generation_is_deterministic_per_seed():
    a = generate_terrain(SMALL, seed=11)
    b = generate_terrain(SMALL, seed=11)
    c = generate_terrain(SMALL, seed=12)
    assert np.array_equal(a.heights_m, b.heights_m)
    assert not np.array_equal(a.heights_m, c.heights_m)


def test_heights_span_zero_to_max_height():
    terrain = generate_terrain(SMALL, seed=3)
    assert terrain.heights_m.dtype == np.float32
    assert terrain.heights_m.shape == (257, 257)
    assert terrain.heights_m.min() == 0.0
    assert terrain.heights_m.max() == pytest.approx(0.06, abs=1e-7)
    assert not terrain.heights_m.flags.writeable


def test_generated_terrain_has_steps_and_rough_patches():
    heights = generate_terrain(TerrainConfig(size_px=513), seed=5).heights_m
    jumps = np.abs(np.diff(heights, axis=1))
    assert (jumps > 0.01).mean() > 0.001  # thresholded steps: cm-high edges between pixels
    assert np.std(heights) > 0.005


def test_invalid_config_is_refused_with_the_field_named():
    with pytest.raises(TerrainConfigError, match='max_height_m=-1'):
        generate_terrain(TerrainConfig(size_px=65, max_height_m=-1.0), seed=0)


def test_pixel_world_convention_matches_architecture():
    heights = np.arange(5 * 7, dtype=np.float32).reshape(5, 7)  # H=5 rows (y), W=7 cols (x)
    terrain = Terrain('t', heights, resolution_m=0.01)
    assert terrain.extent_m == pytest.approx((-0.03, 0.03, -0.02, 0.02))
    x, y = terrain.pixel_to_world(0, 6)
    assert (float(x), float(y)) == pytest.approx((0.03, -0.02))
    row, col = terrain.world_to_pixel(0.03, -0.02)
    assert (float(row), float(col)) == pytest.approx((0.0, 6.0))
    assert terrain.height_at(0.0, 0.0) == pytest.approx(heights[2, 3])
    assert terrain.height_at(0.03, -0.02) == pytest.approx(heights[0, 6])


def test_height_at_is_bilinear_and_vectorised():
    heights = np.array([[0.0, 1.0], [2.0, 3.0]], dtype=np.float32)
    terrain = Terrain('t', heights, resolution_m=1.0)
    assert terrain.height_at(0.0, 0.0) == pytest.approx(1.5)
    assert terrain.height_at(0.5, -0.5) == pytest.approx(1.0)
    values = terrain.height_at(np.array([-0.5, 0.5]), np.array([0.5, 0.5]))
    assert values == pytest.approx([2.0, 3.0])
    assert terrain.height_at(10.0, 10.0) == pytest.approx(3.0)  # outside: edge value


def test_height_at_point_equals_the_vectorised_height_at():
    terrain = generate_terrain(SMALL, seed=4)
    x_min, x_max, y_min, y_max = terrain.extent_m
    rng = np.random.default_rng(0)
    # Inside, on the last pixel centre (row/col clamp) and beyond every edge.
    x = np.concatenate([rng.uniform(x_min - 0.3, x_max + 0.3, 500), [x_max, x_min, 0.0]])
    y = np.concatenate([rng.uniform(y_min - 0.3, y_max + 0.3, 500), [y_max, 0.0, y_min]])
    expected = terrain.height_at(x, y)
    assert [
        terrain.height_at_point(a, b) for a, b in zip(x.tolist(), y.tolist())
    ] == expected.tolist()


def test_flat_terrain():
    flat = Terrain.flat(65, height_m=0.02)
    assert flat.shape_px == (65, 65)
    assert flat.height_at(0.1, -0.2) == pytest.approx(0.02)
