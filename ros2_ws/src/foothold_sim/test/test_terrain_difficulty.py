"""Harder terrains: a slope along +x and an explicit step height, kept through the files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from foothold_sim.errors import TerrainConfigError
from foothold_sim.terrain import TerrainConfig, generate_terrain, load_terrain, save_terrain
from process_supervisor.foothold_cli import main

SIZE_PX = 129


def test_slope_rises_along_x_by_its_tangent():
    flat = generate_terrain(TerrainConfig(size_px=SIZE_PX), seed=4)
    sloped = generate_terrain(TerrainConfig(size_px=SIZE_PX, slope_deg=15.0), seed=4)
    gain = np.diff(sloped.heights_m.astype(np.float64), axis=1).mean() / 0.01
    assert gain == pytest.approx(math.tan(math.radians(15.0)), rel=0.02)
    across = np.diff(sloped.heights_m.astype(np.float64), axis=0).mean() / 0.01
    assert abs(across) < 0.02  # no tilt along y
    ramp = sloped.heights_m - flat.heights_m
    climb_m = (SIZE_PX - 1) * 0.01 * math.tan(math.radians(15.0))
    assert np.ptp(ramp.mean(axis=0)) == pytest.approx(climb_m, abs=0.01)  # the added ramp
    assert sloped.slope_deg == 15.0 and flat.slope_deg == 0.0


def test_step_height_sets_the_step_edges():
    terrain = generate_terrain(TerrainConfig(size_px=257, step_height_m=0.12), seed=5)
    jumps = np.abs(np.diff(terrain.heights_m.astype(np.float64), axis=1))
    assert jumps.max() == pytest.approx(0.12, abs=0.01)  # a step edge plus the rough slope
    assert terrain.heights_m.max() > 0.12
    assert terrain.step_height_m == 0.12


def test_default_config_is_unchanged_by_the_new_fields():
    legacy = generate_terrain(TerrainConfig(size_px=SIZE_PX), seed=6)
    assert float(legacy.heights_m.max()) == pytest.approx(0.06, abs=1e-6)
    assert legacy.step_height_m is None


def test_difficulty_round_trips_through_the_sidecar(tmp_path):
    terrain = generate_terrain(
        TerrainConfig(size_px=SIZE_PX, slope_deg=10.0, step_height_m=0.09), seed=7
    )
    json_path = save_terrain(terrain, tmp_path)
    loaded = load_terrain(json_path)
    assert np.array_equal(loaded.heights_m, terrain.heights_m)
    assert (loaded.slope_deg, loaded.step_height_m) == (10.0, 0.09)
    meta = json.loads(json_path.read_text())
    assert meta['difficulty']['slope_deg'] == 10.0
    assert meta['difficulty']['step_height_m'] == 0.09


@pytest.mark.parametrize(
    'field, value',
    [('slope_deg', -1.0), ('slope_deg', 45.0), ('step_height_m', 0.0), ('step_height_m', 0.5)],
)
def test_impossible_difficulty_is_refused(field, value):
    with pytest.raises(TerrainConfigError, match=field):
        generate_terrain(TerrainConfig(size_px=SIZE_PX, **{field: value}), seed=0)


def generate_argv(out) -> list[str]:
    """argv of `foothold terrain generate` for one small terrain into out."""
    return ['terrain', 'generate', '--count', '1', '--seed', '1', '--out', str(out), '--quiet']


def test_cli_writes_the_difficulty(tmp_path, capsys):
    out = tmp_path / 'hard'
    difficulty = ['--size-px', '65', '--slope-deg', '5', '--step-height-m', '0.06']
    assert main([*generate_argv(out), *difficulty]) == 0
    loaded = load_terrain(out / 'terrain_000.json')
    assert (loaded.slope_deg, loaded.step_height_m) == (5.0, 0.06)
    assert main([*generate_argv(tmp_path / 'bad'), '--size-px', '65', '--slope-deg', '50']) == 2
    assert 'slope_deg=50.0' in capsys.readouterr().err
    assert not (tmp_path / 'bad').exists()  # refused before anything was created
