"""`terrain generate` command."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from foothold_sim.terrain import load_terrain
from foothold_sim.terrain_cli import register, terrain_seeds
from process_supervisor.foothold_cli import main


@pytest.mark.slow
def test_generate_writes_a_set(tmp_path, capsys):
    out = tmp_path / 'set'
    argv = [
        'terrain',
        'generate',
        '--count',
        '2',
        '--seed',
        '3',
        '--out',
        str(out),
        '--size-px',
        '65',
        '--quiet',
    ]
    assert main(argv) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        'terrain_000.json',
        'terrain_000.png',
        'terrain_000_preview.png',
        'terrain_001.json',
        'terrain_001.png',
        'terrain_001_preview.png',
        'terrain_set.json',
    ]
    first, second = load_terrain(out / 'terrain_000.png'), load_terrain(out / 'terrain_001.png')
    assert first.shape_px == (65, 65)
    assert first.seed == terrain_seeds(3, 2)[0] != second.seed
    assert not np.array_equal(first.heights_m, second.heights_m)
    assert json.loads((out / 'terrain_set.json').read_text())['set_seed'] == 3
    assert 'wrote 2 terrains' in capsys.readouterr().out
    assert main(argv) == 2  # second run: refuses to overwrite
    assert 'refusing to overwrite' in capsys.readouterr().err


def test_seeds_do_not_depend_on_count():
    assert terrain_seeds(9, 5)[:2] == terrain_seeds(9, 2)


def test_register_into_a_project_cli():
    parser = argparse.ArgumentParser(prog='foothold')
    register(parser.add_subparsers(dest='command'))
    args = parser.parse_args(['terrain', 'generate', '--count', '1', '--seed', '0', '--out', 'x'])
    assert args.size_px == 2049 and callable(args.func)


@pytest.mark.slow
def test_regenerated_set_gets_a_fresh_set_file_and_a_prefix(tmp_path):
    """terrain_set.json never keeps the seed of terrains that are gone."""
    out = tmp_path / 'set'
    argv = [
        'terrain',
        'generate',
        '--count',
        '1',
        '--seed',
        '3',
        '--out',
        str(out),
        '--size-px',
        '33',
        '--quiet',
    ]
    assert main(argv) == 0
    for path in out.glob('terrain_000*'):
        path.unlink()
    assert main([*argv[:5], '8', *argv[6:]]) == 0  # seed 8 this time
    manifest = json.loads((out / 'terrain_set.json').read_text())
    assert manifest['set_seed'] == 8 and manifest['terrain_ids'] == ['terrain_000']
    assert main([*argv, '--prefix', 'unseen']) == 0
    assert (out / 'unseen_000.png').is_file()
    assert load_terrain(out / 'unseen_000.png').terrain_id == 'unseen_000'
