"""`foothold improve`: collect where the scorer steps, retrain, evaluate held out, repeat."""

from __future__ import annotations

import argparse
import shlex
import sys
from dataclasses import asdict
from pathlib import Path

from foothold_learning import cli_values as values
from foothold_learning.walk_eval_cli import add_gait_argument

BACKENDS = ('local', 'ray')  # closed_loop.walk_eval_runner.BACKENDS (not imported: fast --help)


def _cli(argv: list[str]) -> int:
    """The dataset and learning subcommands, in this process (exit code)."""
    from foothold_learning import dataset_cli, learning_cli

    return (dataset_cli.main if argv[0] == 'dataset' else learning_cli.main)(argv)


def run_improve(args: argparse.Namespace) -> int:
    """Handler: the rounds, then the table and the curve."""
    from foothold_learning.closed_loop.improve import ImproveConfig, improve, terrain_files
    from foothold_learning.closed_loop.improve_report import write_report
    from foothold_learning.errors import OutputExistsError, TerrainInputError
    from foothold_learning.runtime import prepare_environment

    prepare_environment()
    out = Path(args.out)
    if out.exists() and any(out.iterdir()):
        raise OutputExistsError(f'{out} is not empty; choose a new --out')
    train = terrain_files(args.train_terrains)
    heldout = terrain_files(args.heldout_terrains)
    folders = {p.parent.resolve() for p in train}
    if len(folders) != 1:
        raise TerrainInputError(
            'the training terrains must be in one folder (the dataset reads them from it); '
            f'got {len(folders)}: {", ".join(sorted(map(str, folders)))}'
        )
    shared = {p.stem for p in train} & {p.stem for p in heldout}
    if shared and {p.resolve() for p in train} & {p.resolve() for p in heldout}:
        raise TerrainInputError(f'terrains {sorted(shared)} are both training and held out')
    config = ImproveConfig(
        train_terrains=tuple(map(str, train)),
        heldout_terrains=tuple(map(str, heldout)),
        terrains_dir=str(folders.pop()),
        model=args.model,
        rounds=args.rounds,
        runs_per_terrain=args.runs_per_terrain,
        eval_runs_per_terrain=args.eval_runs_per_terrain,
        rim_diameter_m=args.rim_diameter_m,
        seed=args.seed,
        min_gain=args.min_gain,
        patience=args.patience,
        workers=args.workers,
        backend=args.backend,
        ray_address=args.ray_address,
        train_args=tuple(shlex.split(args.train_args)),
        explore_radius_m=args.explore_radius_m,
        gait=args.gait,
    )
    out.mkdir(parents=True, exist_ok=True)

    def report(r) -> None:
        print(
            f'improve: round {r.round} (collected with {r.collect_arm}): {r.recordings} '
            f'recordings, {r.dataset_rows} dataset rows, held-out crossing of '
            f'{config.model} {r.crossing_share:.2f}',
            flush=True,
        )

    rounds = improve(config, out, _cli, on_round=report)
    files = write_report([asdict(r) for r in rounds], out)
    print(files[0].read_text())
    print(f'wrote {", ".join(p.name for p in files)} and improve.json to {out}')
    return 0


def explore_radius(text: str) -> float:
    """Type: an explore radius within the foothold selector's reach."""
    from foothold_sim.exploration import explore_radius_problem

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    problem = explore_radius_problem(value)
    if problem is not None:
        raise argparse.ArgumentTypeError(problem)
    return value


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add `improve` to a CLI's subparsers."""
    parser = subparsers.add_parser(
        'improve',
        help='feedback loop: collect where the scorer steps, retrain, evaluate held out',
        description="Rounds of collection with the previous round's scorer, dataset append, "
        'training and a held-out walk-eval (docs/closed_loop.md, "The feedback loop").',
    )
    parser.add_argument('--train-terrains', required=True, nargs='+', help='terrain folder(s)')
    parser.add_argument('--heldout-terrains', required=True, nargs='+', help='terrain folder(s)')
    parser.add_argument('--out', required=True, help='output folder (new or empty)')
    parser.add_argument('--model', choices=('svr', 'cnn'), default='cnn', help='scorer (cnn)')
    parser.add_argument('--rounds', type=values.AT_LEAST_ONE, default=4, help='at most (4)')
    parser.add_argument(
        '--runs-per-terrain',
        type=values.AT_LEAST_ONE,
        default=2,
        help='collection trials per training terrain and round (2)',
    )
    parser.add_argument(
        '--eval-runs-per-terrain',
        type=values.AT_LEAST_ONE,
        default=2,
        help='held-out trials per terrain, the same every round (2)',
    )
    parser.add_argument(
        '--rim-diameter-m', type=values.POSITIVE, default=3.0, help='start rim (3.0 m)'
    )
    parser.add_argument('--seed', type=int, default=0, help='seed of every round (0)')
    parser.add_argument(
        '--min-gain',
        type=values.NON_NEGATIVE,
        default=0.0,
        help='held-out crossing share a round must add to its best to go on (0)',
    )
    parser.add_argument(
        '--patience', type=values.AT_LEAST_ONE, default=1, help='rounds without gain (1)'
    )
    parser.add_argument(
        '--explore-radius-m',
        type=explore_radius,
        default=0.0,
        help='collection swings go to a random candidate within R of the chosen foothold (0)',
    )
    add_gait_argument(parser)
    parser.add_argument('--workers', type=values.AT_LEAST_ONE, default=1, help='processes (1)')
    parser.add_argument('--backend', choices=BACKENDS, default='local', help='local or ray')
    parser.add_argument('--ray-address', default=None, help="with --backend ray: 'auto' or H:P")
    parser.add_argument(
        '--train-args',
        default='',
        help="extra `foothold train` flags, quoted, e.g. '--epochs 20 --cnn-variant modern'",
    )
    parser.set_defaults(func=run_improve)
    return parser


def main(argv: list[str] | None = None) -> int:
    """`python -m foothold_learning.improve_cli ...`."""
    parser = argparse.ArgumentParser(prog='foothold')
    register(parser.add_subparsers(dest='command', required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == '__main__':
    sys.exit(main())
