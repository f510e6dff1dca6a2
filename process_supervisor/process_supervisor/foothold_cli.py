"""The `foothold` command line: one entry point for every package's offline tools."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from process_supervisor.cli_shell import OneLineParser, run_command

# Each package contributes its subcommands through `register(subparsers)`. The imports are
# explicit (one function per package) and lazy, so a missing workspace package only drops
# its own subcommands; heavy imports stay inside the command handlers.


def _register_sim(subparsers: Any) -> None:
    from foothold_sim import terrain_cli

    terrain_cli.register(subparsers)


def _register_collection(subparsers: Any) -> None:
    from process_supervisor import cli

    cli.register(subparsers)


def _register_tools(subparsers: Any) -> None:
    from process_supervisor import demo, run_cli

    run_cli.register(subparsers)
    demo.register(subparsers)


def _register_recorder(subparsers: Any) -> None:
    from foothold_recorder import bag_cli

    bag_cli.register(subparsers)


def _register_learning(subparsers: Any) -> None:
    from foothold_learning import dataset_cli, improve_cli, learning_cli, walk_eval_cli

    dataset_cli.register(subparsers)
    learning_cli.register(subparsers)
    walk_eval_cli.register(subparsers)
    improve_cli.register(subparsers)


# In the order of --help: make terrains, collect, learn, then the tools.
REGISTRARS = (
    ('foothold_sim', _register_sim),
    ('process_supervisor', _register_collection),
    ('foothold_learning', _register_learning),
    ('foothold_recorder', _register_recorder),
    ('process_supervisor', _register_tools),
)


def build_parser() -> argparse.ArgumentParser:
    """Build the parser with the subcommands of every installed package."""
    parser = OneLineParser(
        prog='foothold',
        description='Foothold: learn from simulation which footholds of a legged robot slip.',
    )
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    for package, register in REGISTRARS:
        try:
            register(subparsers)
        except ImportError as err:
            print(
                f'foothold: skipping the {package} commands ({err}); is the workspace built '
                'and env.sh sourced?',
                file=sys.stderr,
            )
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
