"""The `foothold` command line: one entry point for every package's offline tools."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from process_supervisor.cli_shell import OneLineParser, run_command

# Each module contributes its subcommands through `register(subparsers)`; modules are
# imported only to declare arguments, heavy imports stay inside the command handlers.
SUBCOMMAND_MODULES = (
    'foothold_sim.terrain_cli',
    'process_supervisor.cli',
    'foothold_learning.dataset_cli',
    'foothold_learning.learning_cli',
    'foothold_learning.walk_eval_cli',
    'process_supervisor.run_cli',
    'process_supervisor.demo',
)


def build_parser() -> argparse.ArgumentParser:
    """Build the parser with the subcommands of every installed package."""
    parser = OneLineParser(
        prog='foothold',
        description='Foothold: learn from simulation which footholds of a legged robot slip.',
    )
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    for module_name in SUBCOMMAND_MODULES:
        try:
            module = importlib.import_module(module_name)
        except ImportError as err:
            print(f'foothold: skipping {module_name} ({err}); is the workspace built and '
                  'env.sh sourced?', file=sys.stderr)
            continue
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the command line and run the chosen subcommand; returns the exit code.

    Errors follow one convention (process_supervisor.cli_shell): one line, exit code 2 for
    bad input, 1 for a failed run, 130 on Ctrl-C.
    """
    args = build_parser().parse_args(argv)
    return run_command(args.func, args)


if __name__ == '__main__':
    sys.exit(main())
