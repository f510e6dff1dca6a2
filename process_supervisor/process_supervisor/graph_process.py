"""One process or three per graph: the command of a graph composed into one process.

`three`: simulator, robot supervisor and recorder are three processes of one process
group. `one` (default): the same nodes in the `collection_graph` executable of
foothold_supervisor (one rclpy context, one executor; docs/process_supervisor.md, "One process
per graph"). Each node's `-p name:=value` becomes `-p <node>:name:=value` on the one command
line, so every node gets exactly the parameters it gets as a process of its own.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import StrEnum
from pathlib import Path

from process_supervisor.errors import InputError
from process_supervisor.process_group import Command

ROS_ARGS = '--ros-args'
PARAMETER_FLAG = '-p'
# (command name, package, executable) of the composed graph; its log is <name>.log.
COMPOSED_GRAPH = ('collection_graph', 'foothold_supervisor', 'collection_graph')


class GraphProcess(StrEnum):
    """How many processes one graph start is."""

    ONE = 'one'
    THREE = 'three'


# One process per graph: 1.2 to 1.5 times the footholds per CPU second of three, and a
# 2-worker campaign that scales with the machine (docs/process_supervisor.md, "One process
# per graph"). `three` keeps the per-node CPU figures and suits a machine shared with other work.
DEFAULT_GRAPH_PROCESS = GraphProcess.ONE


def node_parameters(command: Command) -> list[str]:
    """`-p <node>:name:=value` for every `-p name:=value` of one node command."""
    args = list(command.argv[1:])
    if not args:
        return []
    if args[0] != ROS_ARGS or len(args) % 2 == 0:
        raise InputError(
            f'{command.name}: cannot compose {command.argv!r} into one process; a node command'
            f' must be <executable> {ROS_ARGS} followed by {PARAMETER_FLAG} name:=value pairs'
            ' (or use --graph-process three)'
        )
    composed = []
    for flag, assignment in zip(args[1::2], args[2::2]):
        if flag != PARAMETER_FLAG or ':=' not in assignment:
            raise InputError(
                f'{command.name}: only {PARAMETER_FLAG} name:=value arguments can be composed'
                f' into one process, got {flag} {assignment} (or use --graph-process three)'
            )
        composed += [PARAMETER_FLAG, f'{command.name}:{assignment}']
    return composed


def composed_command(commands: Sequence[Command], executable: Path) -> Command:
    """The node commands of one graph start as one `collection_graph` command."""
    argv = [str(executable), ROS_ARGS]
    for command in commands:
        argv += node_parameters(command)
    return Command(COMPOSED_GRAPH[0], tuple(argv))
