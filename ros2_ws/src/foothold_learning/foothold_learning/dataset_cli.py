"""`foothold dataset build|plot`: recordings -> HDF5 dataset, and its figures."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from foothold_learning.dataset.build_config import PATCH_CENTRES, DatasetConfig
from foothold_learning.dataset.reader import SLIP_TARGETS

EXIT_OK = 0


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the `dataset` command (with `build` and `plot`) to the `foothold` CLI."""
    parser = subparsers.add_parser(
        'dataset', help='build the HDF5 foothold dataset, plot it', description=__doc__
    )
    commands = parser.add_subparsers(dest='dataset_command', required=True)

    build = commands.add_parser(
        'build',
        help='recordings -> dataset.h5',
        description='Label every foothold of the recordings, extract its heightmap patch and '
        'write the dataset (docs/dataset_schema.md). Bad inputs are skipped and '
        'listed in the report.',
    )
    build.add_argument(
        'recordings',
        nargs='+',
        metavar='RECORDINGS',
        help='recording files or folders (searched recursively for *.json)',
    )
    build.add_argument(
        '--terrains',
        required=True,
        metavar='DIR',
        help='folder with <terrain_id>.png + <terrain_id>.json',
    )
    build.add_argument('--out', required=True, metavar='dataset.h5', help='output file')
    build.add_argument(
        '--append',
        action='store_true',
        help='add recordings not yet in --out (by sha256), keep the rest',
    )
    defaults = DatasetConfig()
    build.add_argument(
        '--slip-threshold-m',
        type=float,
        default=None,
        help=f'after_slip filter threshold (default {defaults.slip_threshold_m})',
    )
    build.add_argument(
        '--min-stance-duration-s',
        type=float,
        default=None,
        help=f'short_touchdown filter threshold (default {defaults.min_stance_duration_s})',
    )
    build.add_argument(
        '--centre',
        choices=PATCH_CENTRES,
        default=None,
        help='centre patches on the ball centre at touchdown (foot, default: '
        'where a planner places the foot) or on the contact point',
    )
    build.add_argument('--no-progress', action='store_true', help='no progress bar')
    build.set_defaults(func=_run_build)

    plot = commands.add_parser(
        'plot',
        help='figures of a dataset (PNG)',
        description='Slip histogram, footholds on each terrain and '
        'galleries of patches (thesis section 4.1).',
    )
    plot.add_argument('dataset', metavar='dataset.h5')
    plot.add_argument('--out', required=True, metavar='DIR', help='folder for the PNG files')
    plot.add_argument(
        '--terrains',
        default=None,
        metavar='DIR',
        help='terrain folder (default: the one the dataset was built from)',
    )
    plot.add_argument('--seed', type=int, default=0, help='seed of the example choice')
    plot.add_argument(
        '--target',
        choices=SLIP_TARGETS,
        default=None,
        help='label the figures show: foot (ball centre, default where the file has it) or '
        'contact (contact point)',
    )
    plot.set_defaults(func=_run_plot)
    return parser


def _config_from_args(args: argparse.Namespace) -> DatasetConfig | None:
    """A config with the overridden thresholds, or None to use the default / stored one."""
    from foothold_learning.errors import DatasetError

    overrides = {
        name: getattr(args, name)
        for name in ('slip_threshold_m', 'min_stance_duration_s')
        if getattr(args, name) is not None
    }
    if args.centre is not None:
        overrides['patch_centre'] = args.centre
    if not overrides:
        return None
    try:
        return DatasetConfig(**overrides)
    except ValueError as err:
        raise DatasetError(f'{err}; fix the threshold flags') from None


# Errors are raised, not printed: the `foothold` shell (process_supervisor.cli_shell) turns
# them into one line and the exit code of the convention (2 bad input, 1 failed run).
def _run_build(args: argparse.Namespace) -> int:
    from foothold_learning.dataset.builder import build_dataset

    report = build_dataset(
        args.recordings,
        args.terrains,
        args.out,
        config=_config_from_args(args),
        append=args.append,
        progress=not args.no_progress,
    )
    print(report.summary())
    return EXIT_OK


def _run_plot(args: argparse.Namespace) -> int:
    from foothold_learning.dataset.plots import plot_dataset

    written = plot_dataset(
        args.dataset, args.out, terrains_dir=args.terrains, seed=args.seed, target=args.target
    )
    for path in written:
        print(path)
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Run `dataset ...` on its own (the `foothold` CLI calls `register` instead)."""
    parser = argparse.ArgumentParser(prog='foothold')
    register(parser.add_subparsers(dest='command', required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == '__main__':
    sys.exit(main())
