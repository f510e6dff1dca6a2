"""`foothold demo`: the whole pipeline on an embedded default, as a user would type it.

terrains -> supervised collection (2 workers) -> HDF5 dataset -> SVR + CNN -> evaluation ->
score map of a terrain never used for training -> a guided walk on stepping stones with the
shipped reference models -> report. Each stage is the same `foothold` subcommand a user runs
by hand; the commands are printed and saved next to the results. The demo's own campaign is
too short to say much; the reference models (trained on a larger campaign, shipped with
foothold_learning) show what a trained scorer does, beside their leave-one-terrain-out table.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path

DEFAULT_OUT = Path('demo_out')  # in the folder the demo runs in (`make demo`: the checkout)
# The unseen terrain's id must not be one of the collection terrains' (terrain_000, ...):
# a score map of `terrain_000` would read as one of a training terrain.
UNSEEN_PREFIX = 'unseen'


@dataclass(frozen=True)
class DemoConfig:
    """The embedded default: small enough for about 10 minutes on 2 cores."""

    terrain_count: int = 3  # collection terrains (thesis: 8)
    terrain_size_px: int = 2049  # thesis 3.1.2: 2049 x 2049 px, 1 cm per pixel
    seed: int = 2016
    workers: int = 2
    collect_duration: str = '7m'
    max_graph_lifetime: str = '2m'  # planned restarts within the demo (and more, shorter runs)
    cnn_epochs: int = 40
    heading_deg: float = 0.0
    # The guided walk: nominal against the reference CNN on one held-out stepping-stones
    # terrain (walk-eval's 3 m rim fits a 401 px terrain), a few paired trials.
    walk_family: str = 'stones'
    walk_level: int = 2  # 4 cm gaps: the crawl walks a while, and its footholds decide
    walk_size_px: int = 401
    walk_seed: int = 4016  # not a seed of the reference models' terrains
    walk_runs: int = 2
    walk_models: str = 'reference'


def stage_commands(config: DemoConfig, out: Path) -> list[tuple[str, list[str]]]:
    """The `foothold` commands of the demo, in order, with a title each."""
    terrains, holdout = out / 'terrains', out / 'holdout_terrain'
    dataset, models = out / 'dataset.h5', out / 'models'
    size = ['--size-px', str(config.terrain_size_px)]
    return [
        (
            'generate the collection terrains',
            [
                'terrain',
                'generate',
                '--count',
                str(config.terrain_count),
                '--seed',
                str(config.seed),
                '--out',
                str(terrains),
                *size,
            ],
        ),
        (
            'generate a terrain that is never used for training',
            [
                'terrain',
                'generate',
                '--count',
                '1',
                '--seed',
                str(config.seed + 1000),
                '--out',
                str(holdout),
                '--prefix',
                UNSEEN_PREFIX,
                *size,
            ],
        ),
        (
            f'collect for {config.collect_duration} with {config.workers} supervised graphs',
            [
                'collect',
                '--terrains',
                str(terrains),
                '--out',
                str(out / 'campaign'),
                '--workers',
                str(config.workers),
                '--duration',
                config.collect_duration,
                '--max-graph-lifetime',
                config.max_graph_lifetime,
                '--seed',
                str(config.seed),
            ],
        ),
        (
            'build the HDF5 dataset',
            [
                'dataset',
                'build',
                str(out / 'campaign' / 'recordings'),
                '--terrains',
                str(terrains),
                '--out',
                str(dataset),
            ],
        ),
        ('plot the dataset', ['dataset', 'plot', str(dataset), '--out', str(out / 'figures')]),
        (
            'train the SVR baseline and the CNN',
            [
                'train',
                str(dataset),
                '--model',
                'both',
                '--out',
                str(models),
                '--seed',
                str(config.seed),
                '--epochs',
                str(config.cnn_epochs),
            ],
        ),
        (
            'evaluate (RMSE table, scatter plots, learning curve)',
            [
                'evaluate',
                '--dataset',
                str(dataset),
                '--models',
                str(models),
                '--out',
                str(out / 'evaluation'),
            ],
        ),
        (
            'score the unseen terrain',
            [
                'scoremap',
                str(holdout / f'{UNSEEN_PREFIX}_000.png'),
                '--models',
                str(models),
                '--heading',
                str(config.heading_deg),
                '--out',
                str(out / 'scoremaps'),
            ],
        ),
        (
            'generate a stepping-stones terrain for the guided walk',
            [
                'terrain',
                'generate',
                '--family',
                config.walk_family,
                '--level',
                str(config.walk_level),
                '--count',
                '1',
                '--seed',
                str(config.walk_seed),
                '--size-px',
                str(config.walk_size_px),
                '--prefix',
                config.walk_family,
                '--out',
                str(out / 'walk_terrains'),
                '--quiet',
            ],
        ),
        (
            'guided walk on stepping stones: nominal against the reference CNN',
            [
                'walk-eval',
                '--terrains',
                str(out / 'walk_terrains'),
                '--models',
                config.walk_models,
                '--arms',
                'nominal,cnn',
                '--gait',
                'family',  # the crawl made for stones, trenches and stairs
                '--runs-per-terrain',
                str(config.walk_runs),
                '--seed',
                str(config.seed),
                '--out',
                str(out / 'walk_eval'),
            ],
        ),
        ('write the report', ['report', '--campaign', str(out)]),
    ]


def run_demo(args: argparse.Namespace) -> int:
    """Run every stage; stop at the first failing one and say which."""
    from process_supervisor.foothold_cli import main as foothold

    config = DemoConfig(collect_duration=args.collect_duration)
    out = (args.out or DEFAULT_OUT) / datetime.now(UTC).strftime('%Y%m%dT%H%M%SZ')
    out.mkdir(parents=True)
    (out / 'demo_config.json').write_text(json.dumps(asdict(config), indent=2) + '\n')
    stages = stage_commands(config, out)
    started = time.monotonic()
    with open(out / 'commands.sh', 'w') as script:
        script.write('# The commands this demo ran (source env.sh first)\n')
        for number, (title, argv) in enumerate(stages, 1):
            command = 'foothold ' + shlex.join(argv)
            script.write(command + '\n')
            script.flush()
            print(f'\n== [{number}/{len(stages)}] {title}\n$ {command}', flush=True)
            code = foothold(argv)
            if code:
                print(
                    f'foothold demo: stage {number} ({title}) failed with exit code {code};'
                    f' its output is above, results so far are in {out}',
                    file=sys.stderr,
                )
                return code
    _link_latest(out)
    minutes = (time.monotonic() - started) / 60
    print(f'\n== demo finished in {minutes:.1f} min; everything is in {out}')
    _print_results(out)
    return 0


def _link_latest(out: Path) -> None:
    latest = out.parent / 'latest'
    latest.unlink(missing_ok=True)
    latest.symlink_to(out.name)


def _print_results(out: Path) -> None:
    """The evaluation tables: RMSE against same-kind baselines, heavy-slip ranking metrics."""
    table = out / 'evaluation' / 'metrics.md'
    if table.is_file():
        print(
            f'\nRMSE against same-kind baselines and heavy-slip ranking (ROC-AUC, average '
            f'precision, tail rates) ({table}):\n{table.read_text()}'
        )
    _print_reference_table()
    walk = out / 'walk_eval' / 'walk_eval.md'
    if walk.is_file():
        print(
            '\nThe guided walk on stepping stones, nominal against the reference CNN '
            f'(walk-eval, {DemoConfig.walk_runs} paired trials; {walk}):\n{walk.read_text()}'
        )
    print(f'report: {out / "report.html"}  (open it in a browser)')


def _print_reference_table() -> None:
    """The shipped reference models' leave-one-terrain-out table (its summary and paired
    tests, as the tool wrote them): this demo's own campaign is too small to rank models."""
    from foothold_learning.models.reference import reference_root

    table = reference_root() / 'loto' / 'crossval.md'
    if not table.is_file():
        print(f'(no reference table at {table})')
        return
    lines = table.read_text().splitlines()
    start = next((i for i, line in enumerate(lines) if line.startswith('### Mean')), 0)
    print(
        '\nThe reference models (docs/reference_models.md), every terrain held out once '
        f'(excerpt of {table}):\n' + '\n'.join(lines[:3] + lines[start:])
    )


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `foothold demo`."""
    parser = subparsers.add_parser(
        'demo',
        help='run the whole pipeline on an embedded default (~10 min after setup)',
        description='Generate terrains, collect with 2 supervised graphs, build the dataset, '
        'train SVR and CNN, evaluate, score an unseen terrain, walk stepping stones with the '
        'shipped reference CNN against the nominal crawl, write the report.',
    )
    parser.add_argument(
        '--out',
        type=Path,
        default=None,
        help=f'parent folder of the demo run (default {DEFAULT_OUT})',
    )
    parser.add_argument(
        '--collect-duration',
        default=DemoConfig.collect_duration,
        help='length of the collection stage, e.g. 90s or 5m',
    )
    parser.set_defaults(func=run_demo)
