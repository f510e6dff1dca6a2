"""`terrain generate`: write a set of generated terrains (the project-wide `foothold` CLI calls
`register`; `python -m foothold_sim.terrain_cli` runs it standalone)."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from foothold_msgs_py.atomic_file import write_json
from foothold_msgs_py.input_checks import MAX_IDENTIFIER_CHARS
from foothold_sim.errors import TerrainConfigError, TerrainExistsError
from foothold_sim.terrain import TerrainConfig, check_family_fits, generate_terrain
from foothold_sim.terrain_families import (
    FAMILIES,
    FAMILY_CONFIGS,
    FAMILY_THESIS,
    LADDERS,
    FamilyConfig,
    family_params,
    family_to_dict,
    make_family,
)
from foothold_sim.terrain_io import save_terrain, terrain_paths

TERRAIN_SET_FILE = 'terrain_set.json'  # the resolved config of a whole set, next to it
DEFAULT_PREFIX = 'terrain'
# A thesis-size terrain takes seconds and ~10 MB: a set beyond this is a typo, not a plan.
MAX_TERRAIN_COUNT = 1000
SEED_MAX = 2**32 - 1  # numpy SeedSequence takes a non-negative seed


def terrain_seeds(seed: int, count: int) -> list[int]:
    """Per-terrain seeds derived from the set seed; terrain i's seed does not depend on count."""
    children = np.random.SeedSequence(seed).spawn(count)
    return [int(child.generate_state(1, dtype=np.uint32)[0]) for child in children]


def terrain_id(index: int, prefix: str = DEFAULT_PREFIX) -> str:
    """Identifier of the index-th terrain of a set: terrain_000, terrain_001, ..."""
    return f'{prefix}_{index:03d}'


def check_set_request(count: int, seed: int, prefix: str) -> None:
    """TerrainConfigError for a count, seed or prefix that cannot make a set."""
    if not 1 <= count <= MAX_TERRAIN_COUNT:
        raise TerrainConfigError(
            f'--count {count} is outside [1, {MAX_TERRAIN_COUNT}]; '
            'generate a set of at most that many terrains'
        )
    if not 0 <= seed <= SEED_MAX:
        raise TerrainConfigError(
            f'--seed {seed} is out of range; pass an integer in [0, {SEED_MAX}]'
        )
    if not prefix or not all(c.isalnum() or c in '_-' for c in prefix) or not prefix.isascii():
        raise TerrainConfigError(f'--prefix {prefix!r} must be letters, digits, _ or -')
    longest = len(terrain_id(MAX_TERRAIN_COUNT - 1, prefix))
    if longest > MAX_IDENTIFIER_CHARS:
        raise TerrainConfigError(
            f'--prefix has {len(prefix)} characters: its terrain ids would have {longest}, the '
            f'recorder takes at most {MAX_IDENTIFIER_CHARS}; pass a shorter --prefix'
        )


def generate_set(
    count: int,
    seed: int,
    out_dir: Path,
    config: TerrainConfig,
    progress: bool = True,
    prefix: str = DEFAULT_PREFIX,
    family: FamilyConfig | None = None,
) -> list[Path]:
    """Generate and save `count` terrains into `out_dir`; return the JSON sidecar paths.

    Refuses before writing anything if a terrain of the set exists already; the set file
    always describes the terrains written last (never a stale seed).
    """
    from tqdm import tqdm

    check_set_request(count, seed, prefix)
    check_family_fits(config, family)
    ids = [terrain_id(i, prefix) for i in range(count)]
    existing = [str(p) for i in ids for p in terrain_paths(out_dir, i) if p.exists()]
    if existing:
        raise TerrainExistsError(
            f'refusing to overwrite {existing[0]} (and {len(existing) - 1}'
            ' more); remove them or choose another --out'
        )
    out_dir.mkdir(parents=True, exist_ok=True)
    seeds = terrain_seeds(seed, count)
    paths = []
    for index in tqdm(range(count), desc='terrains', unit='terrain', disable=not progress):
        terrain = generate_terrain(config, seeds[index], terrain_id=ids[index], family=family)
        paths.append(save_terrain(terrain, out_dir))
    manifest = {
        'set_seed': seed,
        'count': count,
        'terrain_seeds': seeds,
        'terrain_ids': ids,
        'config': dataclasses.asdict(config),
        'family': family_to_dict(family),
    }
    # the terrains are new: so is their set
    write_json(out_dir / TERRAIN_SET_FILE, manifest, replace=True, indent=2)
    return paths


PARAM_HELP = {
    'gap_m': 'gap width between stones / trench width, m',
    'gap_depth_m': 'gap or trench floor below the stone tops / ground, m',
    'stone_min_m': 'smallest stone side, m (at least the 5 cm ball)',
    'stone_max_m': 'largest stone side, m',
    'top_jitter_m': 'each stone top raised by a uniform draw up to this, m',
    'spacing_m': 'solid ground between trenches, m',
    'spacing_jitter': 'each solid band drawn within +- this share of spacing',
    'step_m': 'step height, m',
    'tread_m': 'tread (ring) width, m',
    'flight_steps': 'steps up, then as many down, along every radial walk',
}


def _param_flag(name: str) -> str:
    """Command-line flag of a family parameter: gap_depth_m -> --gap-depth-m."""
    return '--' + name.replace('_', '-')


def _all_family_params() -> list[str]:
    """Every family parameter name once, in family order."""
    return list(dict.fromkeys(p for name in FAMILY_CONFIGS for p in family_params(name)))


def family_from_args(args: argparse.Namespace) -> FamilyConfig | None:
    """The family config of `terrain generate`'s flags, or TerrainConfigError saying why not."""
    given = {p: getattr(args, p) for p in _all_family_params() if getattr(args, p) is not None}
    foreign = [p for p in given if p not in family_params(args.family)]
    if foreign:
        flags = ', '.join(_param_flag(p) for p in foreign)
        own = ', '.join(_param_flag(p) for p in family_params(args.family)) or 'none'
        raise TerrainConfigError(
            f'{flags} is not a parameter of --family {args.family} (its parameters: {own})'
        )
    if args.family == FAMILY_THESIS and args.level is not None:
        raise TerrainConfigError(
            f'--level is a rung of a family ladder; thesis has none. Pass --family '
            f'{"/".join(FAMILIES[1:])} with --level'
        )
    if args.level is not None and LADDERS[args.family][0] in given:
        raise TerrainConfigError(
            f'--level {args.level} and {_param_flag(LADDERS[args.family][0])} both set the '
            f'{args.family} difficulty; pass one of them'
        )
    return make_family(args.family, args.level, given)


def _run_generate(args: argparse.Namespace) -> int:
    """Handler of `terrain generate`; errors are raised for the `foothold` shell to map."""
    config = TerrainConfig(
        size_px=args.size_px, slope_deg=args.slope_deg, step_height_m=args.step_height_m
    )
    config.validate()  # before anything is created
    family = family_from_args(args)
    check_family_fits(config, family)
    paths = generate_set(
        args.count,
        args.seed,
        Path(args.out),
        config,
        progress=not args.quiet,
        prefix=args.prefix,
        family=family,
    )
    what = '' if family is None else f' ({family.label()})'
    print(f'wrote {len(paths)} terrains{what} of {args.size_px} x {args.size_px} px to {args.out}')
    return 0


def _ladder_help() -> str:
    """One line per family ladder for --help."""
    return '; '.join(
        f'{name}: {param} ' + ', '.join(f'{round(v * 100):g}' for v in rungs) + ' cm'
        for name, (param, rungs) in LADDERS.items()
    )


def _add_family_args(gen: argparse.ArgumentParser) -> None:
    """--family, --level and every family parameter (None = the family's default)."""
    gen.add_argument(
        '--family',
        choices=FAMILIES,
        default=FAMILY_THESIS,
        help='terrain family (default thesis: the rough terrain of thesis 2.1.1); '
        'docs/terrain_format.md describes each',
    )
    gen.add_argument(
        '--level',
        type=int,
        default=None,
        help=f'rung of the family ladder, 1 = easiest ({_ladder_help()})',
    )
    for param in _all_family_params():
        owners = [n for n in FAMILY_CONFIGS if param in family_params(n)]
        defaults = ', '.join(f'{n} {getattr(FAMILY_CONFIGS[n](), param):g}' for n in owners)
        kind = int if param == 'flight_steps' else float
        gen.add_argument(
            _param_flag(param),
            dest=param,
            type=kind,
            default=None,
            help=f'{PARAM_HELP[param]} (--family {"/".join(owners)}; default {defaults})',
        )


def terrain_summary(path: Path) -> dict:
    """What `terrain info` prints for one terrain file (loaded and validated)."""
    from foothold_sim.terrain import load_terrain

    terrain = load_terrain(path)
    rows, cols = terrain.shape_px
    block = family_to_dict(terrain.family)
    return {
        'terrain_id': terrain.terrain_id,
        'file': str(path),
        'size_px': [rows, cols],
        'resolution_m': terrain.resolution_m,
        'min_height_m': float(terrain.heights_m.min()),
        'max_height_m': float(terrain.heights_m.max()),
        'seed': terrain.seed,
        'family': block['name'],
        'level': block['level'],
        'label': block['label'],
        'params': block['params'],
        'slope_deg': terrain.slope_deg,
        'step_height_m': terrain.step_height_m,
    }


def _run_info(args: argparse.Namespace) -> int:
    """Handler of `terrain info`: one line (or JSON object) per terrain."""
    import json

    for path in args.terrains:
        s = terrain_summary(Path(path))
        if args.json:
            print(json.dumps(s, sort_keys=True))
            continue
        params = ', '.join(f'{k}={v:g}' for k, v in s['params'].items())
        print(
            f'{s["terrain_id"]}: {s["size_px"][0]} x {s["size_px"][1]} px at '
            f'{s["resolution_m"]:g} m, heights {s["min_height_m"]:.3f}..'
            f'{s["max_height_m"]:.3f} m, '
            f'family {s["family"]}, level {s["level"]}, {s["label"]}'
            + (f' ({params})' if params else '')
        )
    return 0


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the `terrain` command (with `generate`) to a CLI's subparsers."""
    terrain = subparsers.add_parser(
        'terrain',
        help='generate and inspect terrains',
        description='Terrain height images (thesis 2.1.1).',
    )
    commands = terrain.add_subparsers(dest='terrain_command', required=True)
    gen = commands.add_parser(
        'generate',
        help='generate a set of rough terrains',
        description='Write terrain_000.png/.json/_preview.png, ...',
    )
    gen.add_argument('--count', type=int, required=True, help='number of terrains')
    gen.add_argument(
        '--seed',
        type=int,
        required=True,
        help='set seed; each terrain gets a seed derived from it',
    )
    gen.add_argument('--out', required=True, help='output directory (files never overwritten)')
    gen.add_argument(
        '--size-px',
        type=int,
        default=TerrainConfig.size_px,
        help=f'image side in pixels at 1 cm (default {TerrainConfig.size_px})',
    )
    gen.add_argument(
        '--slope-deg',
        type=float,
        default=0.0,
        help='tilt the whole terrain by this angle, rising along +x (uphill '
        'for heading 0); default 0',
    )
    gen.add_argument(
        '--step-height-m',
        type=float,
        default=None,
        help='height of the steps on top of the rough layers, m (default: the '
        'thesis mix, steps about 2 cm within 6 cm)',
    )
    gen.add_argument(
        '--prefix',
        default=DEFAULT_PREFIX,
        help=f'terrain ids are <prefix>_000, ... (default {DEFAULT_PREFIX})',
    )
    _add_family_args(gen)
    gen.add_argument('--quiet', action='store_true', help='no progress bar')
    gen.set_defaults(func=_run_generate)
    info = commands.add_parser(
        'info',
        help='print what a terrain file is: size, heights, family and level',
        description='Read <id>.png/.json terrains with the loader and describe them.',
    )
    info.add_argument('terrains', nargs='+', help='terrain .json or .png files')
    info.add_argument('--json', action='store_true', help='one JSON object per line')
    info.set_defaults(func=_run_info)
    return terrain


def main(argv: Sequence[str] | None = None) -> int:
    """Standalone entry point: `python -m foothold_sim.terrain_cli terrain generate ...`."""
    parser = argparse.ArgumentParser(prog='foothold-terrain')
    register(parser.add_subparsers(dest='command', required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == '__main__':
    sys.exit(main())
