"""`foothold run PACKAGE EXECUTABLE`: start a node as `ros2 run` would, with the project's env."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from process_supervisor.errors import InputError
from process_supervisor.ros_environment import ros_environment


def find_executable(package: str, executable: str) -> Path:
    """Find `lib/<package>/<executable>` under the colcon prefixes, as `ros2 run` does."""
    prefixes = os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
    for prefix in filter(None, prefixes):
        candidate = Path(prefix) / 'lib' / package / executable
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return candidate
    raise InputError(
        f"no executable '{executable}' in package '{package}'; "
        'build the workspace (make setup) and source env.sh'
    )


def run(args: argparse.Namespace) -> int:
    """Replace this process with the node, so signals reach it directly."""
    path = find_executable(args.package, args.executable)
    os.execve(path, [str(path), *args.node_args], ros_environment())


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `foothold run`."""
    parser = subparsers.add_parser(
        'run',
        help='run a node executable (like ros2 run), on the project DDS profile',
        description='Run lib/<package>/<executable> from the colcon install. Arguments after '
        'the executable go to the node, e.g. --ros-args -p seed:=3.',
    )
    parser.add_argument('package')
    parser.add_argument('executable')
    parser.add_argument('node_args', nargs=argparse.REMAINDER)
    parser.set_defaults(func=run)
