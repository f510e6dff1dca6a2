"""`terrain generate`: write a set of generated terrains (the project-wide `foothold` CLI calls
`register`; `python -m foothold_sim.terrain_cli` runs it standalone)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from foothold_sim.errors import FootholdSimError
from foothold_sim.terrain import TerrainConfig, generate_terrain
from foothold_sim.terrain_io import save_terrain

TERRAIN_SET_FILE = 'terrain_set.json'  # the resolved config of a whole set, next to it


def terrain_seeds(seed: int, count: int) -> list[int]:
    """Per-terrain seeds derived from the set seed; terrain i's seed does not depend on count."""
    children = np.random.SeedSequence(seed).spawn(count)
    return [int(child.generate_state(1, dtype=np.uint32)[0]) for child in children]


def terrain_id(index: int) -> str:
    """Identifier of the index-th terrain of a set: terrain_000, terrain_001, ..."""
    return f'terrain_{index:03d}'


def generate_set(count: int, seed: int, out_dir: Path, config: TerrainConfig,
                 progress: bool = True) -> list[Path]:
    """Generate and save `count` terrains into `out_dir`; return the JSON sidecar paths."""
    from tqdm import tqdm

    out_dir.mkdir(parents=True, exist_ok=True)
    seeds = terrain_seeds(seed, count)
    paths = []
    for index in tqdm(range(count), desc='terrains', unit='terrain', disable=not progress):
        terrain = generate_terrain(config, seeds[index], terrain_id=terrain_id(index))
        paths.append(save_terrain(terrain, out_dir))
    manifest = {'set_seed': seed, 'count': count, 'terrain_seeds': seeds,
                'terrain_ids': [terrain_id(i) for i in range(count)],
                'config': dataclasses.asdict(config)}
    manifest_path = out_dir / TERRAIN_SET_FILE
    if not manifest_path.exists():
        manifest_path.write_text(json.dumps(manifest, indent=2) + '\n')
    return paths


def _run_generate(args: argparse.Namespace) -> int:
    """Handler of `terrain generate`."""
    if args.count < 1:
        print(f'terrain generate: --count must be >= 1, got {args.count}', file=sys.stderr)
        return 2
    try:
        config = TerrainConfig(size_px=args.size_px, slope_deg=args.slope_deg,
                               step_height_m=args.step_height_m)
        paths = generate_set(args.count, args.seed, Path(args.out), config,
                             progress=not args.quiet)
    except FootholdSimError as err:
        print(f'terrain generate: {err}', file=sys.stderr)
        return 1
    print(f'wrote {len(paths)} terrains of {args.size_px} x {args.size_px} px to {args.out}')
    return 0


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the `terrain` command (with `generate`) to a CLI's subparsers."""
    terrain = subparsers.add_parser('terrain', help='generate and inspect terrains',
                                    description='Terrain height images (thesis 2.1.1).')
    commands = terrain.add_subparsers(dest='terrain_command', required=True)
    gen = commands.add_parser('generate', help='generate a set of rough terrains',
                              description='Write terrain_000.png/.json/_preview.png, ...')
    gen.add_argument('--count', type=int, required=True, help='number of terrains')
    gen.add_argument('--seed', type=int, required=True,
                     help='set seed; each terrain gets a seed derived from it')
    gen.add_argument('--out', required=True, help='output directory (files never overwritten)')
    gen.add_argument('--size-px', type=int, default=TerrainConfig.size_px,
                     help=f'image side in pixels at 1 cm (default {TerrainConfig.size_px})')
    gen.add_argument('--slope-deg', type=float, default=0.0,
                     help='tilt the whole terrain by this angle, rising along +x (uphill '
                          'for heading 0); default 0')
    gen.add_argument('--step-height-m', type=float, default=None,
                     help='height of the steps on top of the rough layers, m (default: the '
                          'thesis mix, steps about 2 cm within 6 cm)')
    gen.add_argument('--quiet', action='store_true', help='no progress bar')
    gen.set_defaults(func=_run_generate)
    return terrain


def main(argv: Sequence[str] | None = None) -> int:
    """Standalone entry point: `python -m foothold_sim.terrain_cli terrain generate ...`."""
    parser = argparse.ArgumentParser(prog='foothold-terrain')
    register(parser.add_subparsers(dest='command', required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == '__main__':
    sys.exit(main())
