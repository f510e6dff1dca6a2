"""`foothold walk-eval`: the closed-loop benchmark (docs/closed_loop.md)."""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

from foothold_learning import cli_values as values

ARMS = ('nominal', 'heuristic', 'random', 'svr', 'cnn', 'oracle')
DEFAULT_ARMS = ('nominal', 'heuristic', 'random', 'svr', 'cnn')  # oracle: on request
BACKENDS = ('local', 'ray')  # closed_loop.walk_eval_runner.BACKENDS (not imported: fast --help)
# --footholds-per-arm adds batches of --runs-per-terrain runs until every arm has this many
# footholds at every level, or each terrain has walked this many runs.
DEFAULT_MAX_RUNS_PER_TERRAIN = 200
DEFAULT_SEED = 0
DEFAULT_THREADS = 1  # the selection latency target is for one core
MAX_STANDING_HEIGHT_M = 0.42  # thigh + shank: a straight leg
POSTURES = ('level', 'slope')  # foothold_sim.gait.POSTURES (not imported: keeps --help fast)
GAIT_THESIS, GAIT_FAMILY = 'thesis', 'family'
GAITS = (GAIT_THESIS, GAIT_FAMILY)


def _parse_arms(text: str) -> list[str]:
    arms = [a.strip() for a in text.split(',') if a.strip()]
    unknown = [a for a in arms if a not in ARMS]
    if not arms or unknown:
        raise argparse.ArgumentTypeError(
            f'arms {unknown or text!r} not understood; choose from {",".join(ARMS)}'
        )
    return list(dict.fromkeys(arms))


def trained_terrains(models: str, terrains: list[Path]) -> tuple[list[str], str]:
    """Walk-eval terrains whose image the models' dataset was built from, and a note when
    this cannot be checked (the dataset or its terrain folder moved)."""
    import json

    import h5py

    from foothold_learning.artifacts import read_json
    from foothold_learning.models.reference import resolve_models, training_terrain_digests

    models = resolve_models(models)
    shipped = training_terrain_digests(models)  # a reference set: its dataset is not shipped
    if shipped is not None:
        digest = lambda p: json.loads(p.read_text()).get('png_sha256')  # noqa: E731
        return [str(p) for p in terrains if digest(p) in shipped], ''
    metas = [Path(models) / f'{m}.json' for m in ('svr', 'cnn')]
    paths = {read_json(p).get('dataset', {}).get('path') for p in metas if p.is_file()}
    digests: set[str] = set()
    for path in paths:
        if not path or not Path(path).is_file():
            return [], f'cannot check held-out terrains: dataset {path} is not there'
        with h5py.File(path, 'r') as f:
            folder = Path(str(f.attrs.get('terrains_dir', '')))
        if not folder.is_dir():
            return [], f'cannot check held-out terrains: {folder} is not there'
        digests |= {json.loads(p.read_text()).get('png_sha256') for p in folder.glob('*.json')}
    same = [str(p) for p in terrains if json.loads(p.read_text()).get('png_sha256') in digests]
    return same, ''


def _default_gait():
    from foothold_sim.gait import GaitConfig

    return GaitConfig()


def gait_config_for(
    standing_height_m: float | None, posture: str | None = None, gait: str = GAIT_THESIS
):
    """None (the crawl's own defaults, untouched) or its GaitConfig with another trunk height
    and/or posture ('level' or 'slope', foothold_sim.posture); gait 'family' starts from the
    family crawl (foothold_sim.gait.family_gait), whose posture is 'slope'."""
    import dataclasses

    from foothold_learning.errors import FootholdLearningError

    if gait == GAIT_FAMILY and posture not in (None, 'slope'):
        raise FootholdLearningError(
            f'--gait family walks the slope posture; drop --posture {posture} or use --gait '
            f'{GAIT_THESIS}'
        )
    changes = {'standing_height_m': standing_height_m, 'posture': posture}
    changes = {name: value for name, value in changes.items() if value is not None}
    if gait == GAIT_FAMILY:
        from foothold_sim.gait import family_gait

        return dataclasses.replace(family_gait(), **changes)
    if not changes:
        return None
    return dataclasses.replace(_default_gait(), **changes)


def add_gait_argument(parser: argparse.ArgumentParser) -> None:
    """`--gait thesis|family`, shared by walk-eval and improve."""
    parser.add_argument(
        '--gait',
        choices=GAITS,
        default=GAIT_THESIS,
        help="crawl of every arm: 'thesis' (the gait's defaults) or 'family' (slope posture "
        'fitted to the coming support, hips within reach: stones, trenches, stairs; '
        'docs/crawl_on_families.md)',
    )


def _standing_height(text: str) -> float:
    value = float(text)
    if not 0.0 < value < MAX_STANDING_HEIGHT_M:
        raise argparse.ArgumentTypeError(
            f'{value} m is outside (0, {MAX_STANDING_HEIGHT_M}) m (hip to foot-ball centre; '
            f'a straight leg is {MAX_STANDING_HEIGHT_M} m)'
        )
    return value


def _scorer_for(arm: str, spec, models: str | None, cache: dict):
    """The in-process scorer of an arm on one trial (models loaded once per arm)."""
    from foothold_learning.closed_loop.walk_eval_runner import TrialJob, scorer_for

    return scorer_for(TrialJob(spec, arm), models, cache)


def _short_cells(results: list, arms: list[str], footholds: int) -> list[str]:
    """'level / arm (n)' for every cell with fewer than `footholds` footholds."""
    counts: dict[tuple[str, str], int] = {}
    for r in results:
        key = (r.spec.level, r.arm)
        counts[key] = counts.get(key, 0) + r.footholds
    levels = sorted({r.spec.level for r in results})
    return [
        f'{level} / {arm} ({counts.get((level, arm), 0)})'
        for level in levels
        for arm in arms
        if counts.get((level, arm), 0) < footholds
    ]


def _run_trials(args: argparse.Namespace, terrains: list[Path], gait_config) -> tuple:
    """All trials of the benchmark: one batch of --runs-per-terrain runs, then more batches
    while --footholds-per-arm is not reached. (specs of the first batch, results)"""
    from foothold_learning.closed_loop.walk_eval import make_specs
    from foothold_learning.closed_loop.walk_eval_runner import JobSettings, TrialJob, run_jobs

    out = Path(args.out)
    settings = JobSettings(
        args.models,
        args.rim_diameter_m,
        str(out / 'recordings') if args.record else None,
        gait_config,
        args.threads,
    )
    results: list = []
    first_specs: list = []
    first_run = 0
    while True:
        specs = make_specs(
            terrains, args.runs_per_terrain, args.seed, args.rim_diameter_m, first_run
        )
        first_specs = first_specs or specs
        jobs = [TrialJob(spec, arm) for spec in specs for arm in args.arms]
        done, before = [0], len(results)

        def report(index: int, result, jobs=jobs, done=done, before=before) -> None:
            done[0] += 1
            spec = jobs[index].spec
            print(
                f'[{before + done[0]}/{before + len(jobs)}] {spec.terrain_id} '
                f'run {spec.run_index} {result.arm}: {result.stop_reason}, '
                f'{result.distance_m:.2f} m, {result.heavy_slips}/{result.footholds} heavy, '
                f'{result.wall_time_s:.0f} s',
                flush=True,
            )

        results += run_jobs(
            jobs, settings, args.workers, args.backend, args.ray_address, on_result=report
        )
        first_run += args.runs_per_terrain
        if not args.footholds_per_arm:
            return first_specs, results
        short = _short_cells(results, args.arms, args.footholds_per_arm)
        if not short:
            return first_specs, results
        if first_run >= args.max_runs_per_terrain:
            print(
                f'walk-eval: warning: after {first_run} runs per terrain, fewer than '
                f'{args.footholds_per_arm} footholds in {"; ".join(short)}',
                file=sys.stderr,
            )
            return first_specs, results
        print(
            f'walk-eval: {len(short)} cells short of {args.footholds_per_arm} footholds; '
            f'adding runs {first_run} to {first_run + args.runs_per_terrain - 1}',
            flush=True,
        )


def check_scorer(scorer, models: str) -> None:
    """ModelFileError unless the scorer answers one candidate at its terrain's centre: the
    crawl falls back to nominal footholds when a scorer raises, which would hide a broken
    model behind plausible numbers."""
    import numpy as np

    from foothold_learning.errors import ModelFileError

    try:
        scorer('LF', 0.0, np.zeros((1, 2)))
    except Exception as err:  # noqa: BLE001 - whatever a broken model raises, say so here
        raise ModelFileError(
            f'the {scorer.name} model in {models} cannot score a foothold '
            f'({type(err).__name__}: {str(err).strip()[:160]}); train it again'
        ) from err


def run_walk_eval(args: argparse.Namespace) -> int:
    """Handler: paired trials for every arm, then the table, figures and the top view."""
    from foothold_learning.errors import FootholdLearningError
    from foothold_learning.runtime import prepare_environment

    prepare_environment()
    gait_config = gait_config_for(  # before anything runs: a contradiction is bad input
        getattr(args, 'standing_height_m', None),
        getattr(args, 'posture', None),
        getattr(args, 'gait', GAIT_THESIS),
    )
    import torch

    from foothold_learning.closed_loop.walk_eval import make_specs
    from foothold_learning.closed_loop.walk_eval_report import top_view, write_outputs
    from foothold_learning.closed_loop.walk_eval_stats import check_pairing, metrics_table
    from foothold_learning.errors import ModelFileError, OutputExistsError, TerrainInputError

    torch.set_num_threads(args.threads)
    from foothold_learning.closed_loop.walk_eval import terrain_files

    terrains = terrain_files([args.terrains] if isinstance(args.terrains, str) else args.terrains)
    learned = [a for a in args.arms if a in ('svr', 'cnn')]
    if learned and not args.models:
        raise ModelFileError(f'arms {learned} need --models (a `foothold train` folder)')
    out = Path(args.out)
    if (out / 'walk_eval.json').exists():
        raise OutputExistsError(f'{out}/walk_eval.json exists; choose a new --out')
    specs = make_specs(terrains, args.runs_per_terrain, args.seed, args.rim_diameter_m)
    cache: dict = {}
    for arm in learned:  # a damaged models folder fails now, not after hours of other arms
        check_scorer(_scorer_for(arm, specs[0], args.models, cache), args.models)
    if args.models:
        same, note = trained_terrains(args.models, terrains)
        if same:
            raise TerrainInputError(
                f'the models were trained on {", ".join(same)}; the benchmark '
                'needs held-out terrains (generate them with another --seed)'
            )
        if note:
            print(f'walk-eval: warning: {note}', file=sys.stderr)
    started = time.perf_counter()
    try:
        specs, results = _run_trials(args, terrains, gait_config)
    except FootholdLearningError as err:
        print(f'foothold walk-eval: error: {" ".join(str(err).split())}', file=sys.stderr)
        return 1
    check_pairing(results)
    table = metrics_table(results, args.seed)
    meta = {
        'command': ' '.join(sys.argv),
        'arms': args.arms,
        'terrains': [str(p) for p in terrains],
        'runs_per_terrain': args.runs_per_terrain,
        'runs_walked_per_terrain': len(results) // max(len(terrains) * len(args.arms), 1),
        'footholds_per_arm': args.footholds_per_arm,
        'workers': args.workers,
        'backend': args.backend,
        'seed': args.seed,
        'rim_diameter_m': args.rim_diameter_m,
        'torch_threads': args.threads,
        'standing_height_m': (gait_config or _default_gait()).standing_height_m,
        'posture': (gait_config or _default_gait()).posture,
        'gait': getattr(args, 'gait', GAIT_THESIS),
        'wall_s': time.perf_counter() - started,
        'machine': platform.platform(),
    }
    payload = write_outputs(results, table, out, meta)
    guided = [a for a in ('cnn', 'svr', 'heuristic') if a in args.arms]
    if 'nominal' in args.arms and guided:
        spec = specs[0]
        pick = lambda arm: next(r for r in results if r.spec == spec and r.arm == arm)  # noqa
        top_view(
            pick('nominal'),
            pick(guided[0]),
            _scorer_for(guided[0], spec, args.models, cache),
            out / 'walk_eval_top_view.png',
        )
    print((out / 'walk_eval.md').read_text())
    print(f'wrote {", ".join(payload["files"])} and walk_eval.json to {out}')
    return 0


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add `walk-eval` to a CLI's subparsers."""
    from foothold_learning.closed_loop.walk_eval import RIM_DIAMETER_M

    parser = subparsers.add_parser(
        'walk-eval',
        help='closed-loop benchmark: nominal vs scorer-chosen footholds',
        description='Paired crawl trials per arm on held-out terrains (docs/closed_loop.md).',
    )
    parser.add_argument(
        '--terrains',
        required=True,
        nargs='+',
        help='folder(s) of held-out terrains, e.g. one per difficulty level',
    )
    parser.add_argument(
        '--models',
        type=values.models_folder,
        help='`foothold train` folder (for the svr and cnn arms), or reference[:patch|state]: '
        'the shipped reference models',
    )
    parser.add_argument(
        '--arms',
        type=_parse_arms,
        default=list(DEFAULT_ARMS),
        help=f'comma-separated arms of {",".join(ARMS)} (default {",".join(DEFAULT_ARMS)}; '
        'oracle knows the true support from the terrain geometry: the upper bound)',
    )
    parser.add_argument(
        '--runs-per-terrain',
        type=values.AT_LEAST_ONE,
        default=2,
        help='paired trials per terrain (default 2)',
    )
    parser.add_argument('--out', required=True, help='output folder')
    parser.add_argument(
        '--seed',
        type=int,
        default=DEFAULT_SEED,
        help='seed of the trial start poses (the same for every arm)',
    )
    parser.add_argument(
        '--rim-diameter-m',
        type=values.POSITIVE,
        default=RIM_DIAMETER_M,
        help=f'start circle and crossing rim (default {RIM_DIAMETER_M} m)',
    )
    parser.add_argument(
        '--threads',
        type=values.THREADS,
        default=DEFAULT_THREADS,
        help='torch threads of the scorers (default 1: one core)',
    )
    parser.add_argument(
        '--standing-height-m',
        type=_standing_height,
        default=None,
        help='trunk height of the crawl for every arm (hip to foot-ball centre; default the '
        "gait's 0.34 m; lower keeps the downhill legs in reach on slopes)",
    )
    parser.add_argument(
        '--posture',
        choices=POSTURES,
        default=None,
        help="trunk posture of the crawl for every arm: 'level' (the gait's default) or "
        "'slope' (trunk tilted with the plane of the stance feet, foothold_sim.posture)",
    )
    add_gait_argument(parser)
    parser.add_argument(
        '--footholds-per-arm',
        type=values.AT_LEAST_ONE,
        default=None,
        help='add batches of --runs-per-terrain runs until every arm has at least this many '
        'footholds at every level (for example 3000)',
    )
    parser.add_argument(
        '--max-runs-per-terrain',
        type=values.AT_LEAST_ONE,
        default=DEFAULT_MAX_RUNS_PER_TERRAIN,
        help=f'stop adding runs here (default {DEFAULT_MAX_RUNS_PER_TERRAIN}); a warning names '
        'the cells still short',
    )
    parser.add_argument(
        '--workers',
        type=values.AT_LEAST_ONE,
        default=1,
        help='trials run on this many processes (or Ray tasks at a time); results do not '
        'depend on it (default 1)',
    )
    parser.add_argument(
        '--backend',
        choices=BACKENDS,
        default='local',
        help="'local' processes (default) or 'ray' tasks, on this machine or --ray-address",
    )
    parser.add_argument(
        '--ray-address',
        default=None,
        help="with --backend ray: 'auto' or HOST:PORT of a running cluster (default: start "
        'one here)',
    )
    parser.add_argument(
        '--record',
        action='store_true',
        help='keep every trial as an ordinary recording in OUT/recordings/ARM',
    )
    parser.set_defaults(func=run_walk_eval)
    return parser
