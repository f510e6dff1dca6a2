"""Terrain families: thesis unchanged, stones/gaps/stairs geometry, ladders, sidecar, refusals."""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pytest

from foothold_sim.errors import TerrainConfigError, TerrainFormatError
from foothold_sim.robot_description import RobotParams
from foothold_sim.terrain import TerrainConfig, generate_terrain, load_terrain, save_terrain
from foothold_sim.terrain_families import (
    FAMILIES,
    FOOT_DIAMETER_M,
    LADDER_M,
    LADDERS,
    GapsConfig,
    StairsConfig,
    StonesConfig,
    make_family,
)
from process_supervisor.foothold_cli import main

# sha256 of heights_m.tobytes() and of the saved PNG for TerrainConfig(size_px=257), seed 21,
# computed with the generator before the families existed: the thesis stays bit for bit.
THESIS_HEIGHTS_SHA256 = '521e5ca9e19bceceab907d1a8f4f1786912791c6534efa5f38059c71b2cd7fcd'
THESIS_PNG_SHA256 = '7bff91d02ca868e72aceaf2fd7087c8a4af7065ddc16539c794dbd9bd664239b'
SLOPED_HEIGHTS_SHA256 = 'e69d7f4001d4cd67e17c7e0080eefe452777b97632d1940f02e191737ec85a1e'
SIZE_PX = 401  # 4 m: a 1.5 m walk-eval rim fits with its edge margin
RES_M = 0.01


def _family_terrain(name: str, level: int | None = None, seed: int = 5, **params):
    family = make_family(name, level, params)
    return generate_terrain(TerrainConfig(size_px=SIZE_PX), seed, family=family)


def _ray(terrain, heading_rad: float, r_from_m: float, r_to_m: float) -> np.ndarray:
    """Heights every 5 mm along a radial line (the walk of a run facing the centre)."""
    r = np.arange(r_from_m, r_to_m, -0.005 if r_to_m < r_from_m else 0.005)
    return np.asarray(terrain.height_at(r * math.cos(heading_rad), r * math.sin(heading_rad)))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, length) of the runs of True in a 1-D mask, edges of the array excluded."""
    padded = np.concatenate(([False], mask, [False])).astype(np.int8)
    starts = np.flatnonzero(np.diff(padded) == 1)
    ends = np.flatnonzero(np.diff(padded) == -1)
    return [(s, e - s) for s, e in zip(starts, ends) if s > 0 and e < len(mask)]


def test_thesis_default_is_bit_identical_to_the_generator_before_families(tmp_path):
    terrain = generate_terrain(TerrainConfig(size_px=257), seed=21)
    assert hashlib.sha256(terrain.heights_m.tobytes()).hexdigest() == THESIS_HEIGHTS_SHA256
    sloped = generate_terrain(TerrainConfig(size_px=257, slope_deg=10.0, step_height_m=0.09), 22)
    assert hashlib.sha256(sloped.heights_m.tobytes()).hexdigest() == SLOPED_HEIGHTS_SHA256
    meta = json.loads(save_terrain(terrain, tmp_path).read_text())
    assert meta['png_sha256'] == THESIS_PNG_SHA256
    assert meta['family'] == {'name': 'thesis', 'level': None, 'label': 'thesis', 'params': {}}
    assert terrain.family is None and terrain.family_name == 'thesis'


def test_cli_family_thesis_is_the_default(tmp_path):
    base = ['terrain', 'generate', '--count', '1', '--seed', '4', '--size-px', '65', '--quiet']
    assert main([*base, '--out', str(tmp_path / 'a')]) == 0
    assert main([*base, '--out', str(tmp_path / 'b'), '--family', 'thesis']) == 0
    a = (tmp_path / 'a' / 'terrain_000.png').read_bytes()
    assert a == (tmp_path / 'b' / 'terrain_000.png').read_bytes()


def test_foot_diameter_is_the_robots_ball():
    assert pytest.approx(2.0 * RobotParams().foot_radius_m) == FOOT_DIAMETER_M


def test_stones_are_flat_topped_with_gaps_of_the_given_width_and_depth():
    terrain = _family_terrain('stones', gap_m=0.06, gap_depth_m=0.12)
    h = terrain.heights_m.astype(np.float64)
    assert set(np.round(np.unique(h), 6)) == {0.0, 0.12}  # floor and flat tops only
    stone = h > 0.06
    gap_runs = [n for col in stone.T for _, n in _runs(~col)]
    stone_runs = [n for col in stone.T for _, n in _runs(col)]
    assert set(gap_runs) == {6}  # every gap between two stones of a column is 6 px = 6 cm
    assert min(stone_runs) >= 15 and max(stone_runs) <= 30  # stone lengths 15..30 cm
    # along x (walk-eval's walk) the columns are separated by straight 6 px gaps
    row_gaps = {n for row in stone for _, n in _runs(~row) if n <= 6}
    assert 6 in row_gaps
    assert stone.any(axis=1).all()  # no straight gap along x: a walk along x meets them
    assert not stone.any(axis=0).all()  # the straight gaps run along y, between columns
    other = _family_terrain('stones', level=3, seed=6).heights_m
    assert not np.array_equal(other, terrain.heights_m)  # the layout is the seed's


def test_stone_top_jitter_raises_each_stone_within_its_bound():
    terrain = _family_terrain('stones', level=2, top_jitter_m=0.03)
    tops = np.unique(terrain.heights_m[terrain.heights_m > 0.05])
    assert tops.min() >= 0.12 - 1e-5 and tops.max() <= 0.15 + 1e-5 and len(tops) > 20


@pytest.mark.parametrize('heading_deg', [0.0, 37.0, 90.0, 200.0, 311.0])
def test_every_walk_to_the_centre_crosses_trenches_at_right_angles(heading_deg):
    """A run starts on a rim facing the centre: along its path each trench is width wide."""
    terrain = _family_terrain('gaps', gap_m=0.08, gap_depth_m=0.10, spacing_m=0.30)
    profile = _ray(terrain, math.radians(heading_deg), 1.5, 0.0)
    trench = profile < 0.05
    widths = [n * 0.005 for _, n in _runs(trench)]
    assert len(widths) >= 3  # every radial walk meets several trenches
    assert all(abs(w - 0.08) <= 0.015 for w in widths)  # ring pixels: within 1.5 px
    assert profile.min() == pytest.approx(0.0, abs=1e-6)
    assert profile.max() == pytest.approx(0.10, abs=1e-5)


def test_trench_widths_are_exact_along_the_axes():
    terrain = _family_terrain('gaps', level=3)
    centre = (SIZE_PX - 1) // 2
    row = terrain.heights_m[centre, centre:] < 0.06
    assert {n for _, n in _runs(row)} == {6}
    band = [n for _, n in _runs(~row)]
    low, high = 0.40 * 0.75 / RES_M, 0.40 * 1.25 / RES_M
    assert all(low - 1 <= n <= high + 1 for n in band)  # solid bands 30..50 cm


@pytest.mark.parametrize('heading_deg', [0.0, 123.0, 250.0])
def test_stairs_go_up_and_down_along_every_radial_walk(heading_deg):
    terrain = _family_terrain('stairs', level=4)  # 8 cm steps, 30 cm treads, 3 per flight
    profile = _ray(terrain, math.radians(heading_deg), 1.5, 0.0)
    plateaus = profile[np.abs(profile / 0.08 - np.round(profile / 0.08)) < 1e-4] / 0.08
    steps = np.diff(np.round(plateaus)).astype(int)
    steps = steps[steps != 0]
    assert set(np.abs(steps)) == {1}  # one step at a time, never a double edge
    assert (steps > 0).sum() >= 2 and (steps < 0).sum() >= 2  # the walk climbs and descends
    assert terrain.heights_m.max() == pytest.approx(3 * 0.08, abs=1e-5)
    levels = np.round(np.unique(terrain.heights_m) / 0.08, 4)
    assert set(levels) == {0.0, 1.0, 2.0, 3.0}


@pytest.mark.parametrize('name', ['stones', 'gaps', 'stairs'])
def test_every_level_is_its_rung_and_round_trips_through_the_sidecar(tmp_path, name):
    param, rungs = LADDERS[name]
    assert rungs == LADDER_M
    for level, rung in enumerate(rungs, start=1):
        terrain = _family_terrain(name, level=level, seed=level)
        assert getattr(terrain.family, param) == rung and terrain.family_level == level
        json_path = save_terrain(terrain, tmp_path / f'{name}{level}')
        loaded = load_terrain(json_path)
        assert loaded.family == terrain.family  # family, level and every parameter
        assert np.array_equal(loaded.heights_m, terrain.heights_m)
        assert loaded.family_label == terrain.family_label
        meta = json.loads(json_path.read_text())
        assert meta['family']['name'] == name and meta['family']['level'] == level
        assert meta['family']['params'][param] == rung
    assert f'{name} L6 ' in terrain.family_label and '12 cm' in terrain.family_label


def test_labels_name_the_family_the_level_and_changed_parameters():
    assert make_family('stones', 3).label() == 'stones L3 gap 6 cm'
    assert make_family('gaps', 1).label() == 'gaps L1 2 cm wide'
    assert make_family('stairs', 6).label() == 'stairs L6 12 cm steps'
    custom = make_family('stones', None, {'gap_m': 0.05, 'gap_depth_m': 0.08})
    assert custom.label() == 'stones gap 5 cm, gap depth 8 cm'
    wider = make_family('stairs', 2, {'tread_m': 0.4})
    assert wider.label() == 'stairs L2 4 cm steps, tread 40 cm'


def test_an_old_sidecar_without_a_family_reads_as_thesis(tmp_path):
    json_path = save_terrain(generate_terrain(TerrainConfig(size_px=65), seed=3), tmp_path)
    meta = json.loads(json_path.read_text())
    del meta['family']
    json_path.write_text(json.dumps(meta))
    loaded = load_terrain(json_path)
    assert loaded.family is None and loaded.family_name == 'thesis'
    assert loaded.family_label == 'thesis'


def test_a_sidecar_with_an_unknown_family_is_refused(tmp_path):
    terrain = _family_terrain('gaps', level=2)
    json_path = save_terrain(terrain, tmp_path)
    meta = json.loads(json_path.read_text())
    meta['family']['name'] = 'lava'
    json_path.write_text(json.dumps(meta))
    with pytest.raises(TerrainFormatError, match="unknown terrain family 'lava'"):
        load_terrain(json_path)


@pytest.mark.parametrize(
    'name, level, params, message',
    [
        ('lava', None, {}, "unknown terrain family 'lava'; choose one of thesis, stones"),
        ('stones', 7, {}, 'level 7 is not on the stones ladder; pass --level 1..6'),
        ('stones', 0, {}, 'level 0 is not on the stones ladder'),
        ('stones', 2, {'gap_m': 0.03}, 'both set the stones difficulty'),
        ('stones', None, {'stone_min_m': 0.03}, 'stone_min_m=0.03 must be in [0.05, 2]'),
        ('gaps', None, {'gap_depth_m': 0.5}, 'gap_depth_m=0.5 must be in [0.01, 0.3]'),
        ('stairs', None, {'step_m': -0.02}, 'step_m=-0.02 must be in [0.01, 0.3]'),
        ('stairs', None, {'gap_m': 0.02}, 'family stairs has no parameter gap_m'),
        ('thesis', 2, {}, 'family thesis takes no family parameters'),
        ('gaps', None, {'gap_m': math.nan}, 'gap_m=nan must be in'),
    ],
)
def test_impossible_family_requests_are_refused(name, level, params, message):
    with pytest.raises(TerrainConfigError, match=message.replace('[', r'\[').replace('.', r'\.')):
        make_family(name, level, params)


@pytest.mark.parametrize(
    'family, size_px, message',
    [
        (StonesConfig(stone_min_m=0.4, stone_max_m=0.3), 401, 'stone_max_m=0.3 is below'),
        (GapsConfig(spacing_m=2.0), 401, 'a walk from the edge to the centre must cross 2'),
        (StairsConfig(flight_steps=5, tread_m=1.0), 401, 'a flight of 5 steps span 5.00 m'),
        (StonesConfig(stone_max_m=1.5), 201, 'half side is 1.00 m'),
        (GapsConfig(spacing_m=0.06, spacing_jitter=0.5), 401, 'narrower than the 0.05 m ball'),
        (StairsConfig(step_m=0.3, flight_steps=4, tread_m=0.1), 401, 'climbs 1.20 m, more than'),
    ],
)
def test_a_pattern_that_cannot_fit_the_terrain_is_refused(family, size_px, message):
    with pytest.raises(TerrainConfigError, match=message.replace('.', r'\.')):
        generate_terrain(TerrainConfig(size_px=size_px), 1, family=family)


def test_a_gap_below_one_pixel_is_refused_at_a_coarse_resolution():
    with pytest.raises(TerrainConfigError, match='gap_m=0.02 m is below the 0.05 m pixel'):
        generate_terrain(
            TerrainConfig(size_px=201, resolution_m=0.05), 1, family=make_family('gaps', 1)
        )


def test_cli_writes_a_family_set_and_its_manifest(tmp_path, capsys):
    out = tmp_path / 'stones'
    argv = ['terrain', 'generate', '--count', '2', '--seed', '3', '--size-px', '201']
    argv += ['--out', str(out), '--quiet', '--family', 'stones', '--level', '4']
    assert main([*argv, '--gap-depth-m', '0.08']) == 0
    assert 'wrote 2 terrains (stones L4 gap 8 cm, gap depth 8 cm) of' in capsys.readouterr().out
    loaded = load_terrain(out / 'terrain_001.json')
    assert loaded.family == StonesConfig(gap_m=0.08, gap_depth_m=0.08, level=4)
    manifest = json.loads((out / 'terrain_set.json').read_text())
    assert manifest['family']['label'] == loaded.family_label
    assert main(['terrain', 'info', str(out / 'terrain_001.json')]) == 0
    info = capsys.readouterr().out
    assert 'family stones, level 4, stones L4 gap 8 cm, gap depth 8 cm' in info
    assert main(['terrain', 'info', '--json', str(out / 'terrain_000.png')]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert (summary['family'], summary['level'], summary['params']['gap_m']) == ('stones', 4, 0.08)


@pytest.mark.parametrize(
    'extra, message',
    [
        (['--family', 'gaps', '--level', '9'], 'level 9 is not on the gaps ladder'),
        (['--family', 'gaps', '--step-m', '0.05'], '--step-m is not a parameter of --family gaps'),
        (['--family', 'stairs', '--step-m', '0.5'], 'step_m=0.5 must be in [0.01, 0.3]'),
        (['--family', 'stairs', '--tread-m', '0.9'], 'a flight of 3 steps span 2.70 m'),
        (['--family', 'stones', '--slope-deg', '5'], 'belong to the thesis family'),
        (['--level', '2'], 'thesis has none'),
        (['--family', 'stones', '--level', '2', '--gap-m', '0.1'], 'both set the stones'),
    ],
)
def test_cli_refuses_a_bad_family_request_in_one_line_and_writes_nothing(
    tmp_path, capsys, extra, message
):
    out = tmp_path / 'bad'
    argv = ['terrain', 'generate', '--count', '1', '--seed', '1', '--size-px', '201']
    assert main([*argv, '--out', str(out), '--quiet', *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_families_cover_what_the_cli_offers():
    assert FAMILIES == ('thesis', 'stones', 'gaps', 'stairs')
