"""One process per graph: the composed `collection_graph` command and its refusals."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest

from foothold_testing.graph_launches import launch
from process_supervisor.errors import InputError
from process_supervisor.graph import RosGraph, ros_graph_commands
from process_supervisor.graph_process import GraphProcess, composed_command, node_parameters
from process_supervisor.process_group import Command


def test_each_node_parameter_is_prefixed_with_its_node(tmp_path: Path) -> None:
    install = tmp_path / 'install'
    (graph,) = RosGraph(install, 'one')(launch(tmp_path))
    assert graph.name == 'collection_graph'
    assert graph.argv[:2] == (
        str(install / 'foothold_supervisor/lib/foothold_supervisor/collection_graph'),
        '--ros-args',
    )
    expected = []
    for command in ros_graph_commands(launch(tmp_path), install):
        for flag, assignment in zip(command.argv[2::2], command.argv[3::2]):
            expected += [flag, f'{command.name}:{assignment}']
    assert list(graph.argv[2:]) == expected
    assert '-p' in expected and 'robot_supervisor:runs:=""' in expected
    assert f'recorder:output_dir:={tmp_path / "rec" / "s001-w0"}' in expected


def test_one_process_is_the_default_and_three_is_a_process_each(tmp_path: Path) -> None:
    default = [c.name for c in RosGraph(tmp_path / 'install')(launch(tmp_path))]
    assert default == ['collection_graph']
    three = RosGraph(tmp_path / 'install', GraphProcess.THREE)(launch(tmp_path))
    assert [c.name for c in three] == ['simulator', 'robot_supervisor', 'recorder']


def test_the_mode_survives_pickling_as_ray_ships_the_builder(tmp_path: Path) -> None:
    builder = pickle.loads(pickle.dumps(RosGraph(tmp_path / 'install', GraphProcess.ONE)))
    assert [c.name for c in builder(launch(tmp_path))] == ['collection_graph']


@pytest.mark.parametrize(
    'argv',
    [
        ('exe', '-p', 'seed:=1'),  # no --ros-args
        ('exe', '--ros-args', '-r', '__node:=other'),  # a remap, not a parameter
        ('exe', '--ros-args', '-p'),  # a flag without its value
        ('exe', '--ros-args', '-p', 'seed'),  # no :=
    ],
)
def test_what_cannot_be_composed_is_refused_with_the_way_out(argv) -> None:
    with pytest.raises(InputError, match='--graph-process three'):
        node_parameters(Command('simulator', argv))


def test_a_node_without_arguments_adds_none(tmp_path: Path) -> None:
    command = composed_command([Command('recorder', ('exe',))], tmp_path / 'cg')
    assert command.argv == (str(tmp_path / 'cg'), '--ros-args')


def test_check_names_the_missing_composed_executable(tmp_path: Path) -> None:
    with pytest.raises(InputError, match='lib/foothold_supervisor/collection_graph'):
        RosGraph(tmp_path / 'install', 'one').check()
    with pytest.raises(ValueError):
        RosGraph(tmp_path / 'install', 'two')
