"""Graph commands from an install prefix and the environment of every node."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from foothold_testing.graph_launches import launch
from process_supervisor.errors import InputError
from process_supervisor.graph import (
    DEFAULT_DDS_PROFILE,
    RosGraph,
    graph_environment,
    ros_graph_commands,
)


def test_commands_follow_the_node_contract(tmp_path: Path) -> None:
    """Executables under <install>/<pkg>/lib/<pkg>/ with the documented parameters."""
    install = tmp_path / 'install'
    sim, robot, recorder = ros_graph_commands(launch(tmp_path), install)
    png = str(tmp_path / 'terrains' / 't0.png')
    assert sim.argv == (
        str(install / 'foothold_sim/lib/foothold_sim/simulator'),
        '--ros-args',
        '-p',
        f'terrain_file:={png}',
        '-p',
        'real_time_factor:=0.0',
        '-p',
        'seed:=1234',
        '-p',
        'lockstep:=true',
    )
    assert robot.argv[0].endswith('foothold_supervisor/lib/foothold_supervisor/robot_supervisor')
    assert f'status_file:={tmp_path / "g" / "status.json"}' in robot.argv
    assert 'seed:=1234' in robot.argv and f'terrain_file:={png}' in robot.argv
    assert recorder.argv[0].endswith('foothold_recorder/lib/foothold_recorder/recorder')
    assert f'output_dir:={tmp_path / "rec" / "s001-w0"}' in recorder.argv
    assert f'terrain_dir:={tmp_path / "terrains"}' in recorder.argv
    assert 'lockstep:=true' in robot.argv and 'runs:=""' in robot.argv
    assert 'reproducible:=false' in recorder.argv


def test_numbered_runs_and_free_running_reach_the_nodes(tmp_path: Path) -> None:
    """A batch goes to the robot supervisor (quoted: a lone index stays a string)."""
    sim, robot, recorder = ros_graph_commands(
        dataclasses.replace(launch(tmp_path), runs='5', lockstep=False), tmp_path
    )
    assert 'runs:="5"' in robot.argv and 'reproducible:=true' in recorder.argv
    assert 'lockstep:=false' in sim.argv and 'lockstep:=false' in robot.argv


def test_bag_states_reach_the_recorder_only_when_asked(tmp_path: Path) -> None:
    """`collect --bag-states`: the recorder writes the state stream into its bags too."""
    *_, default = ros_graph_commands(launch(tmp_path), tmp_path)
    *_, with_states = RosGraph(tmp_path, bag_states=True).node_commands(launch(tmp_path))
    assert not any(arg.startswith('bag_states:=') for arg in default.argv)
    assert with_states.argv == (*default.argv, '-p', 'bag_states:=true')


def test_missing_install_is_refused_with_advice(tmp_path: Path) -> None:
    """RosGraph.check names the missing executables and says how to build them."""
    with pytest.raises(InputError, match='make setup.*--install'):
        RosGraph(tmp_path / 'install').check()


def test_environment_sets_domain_profile_and_rmw() -> None:
    """Inherited environment plus the three ROS settings."""
    env = graph_environment(42, base_env={'HOME': '/home/x', 'ROS_DOMAIN_ID': '0'})
    assert env['HOME'] == '/home/x' and env['ROS_DOMAIN_ID'] == '42'
    assert env['RMW_IMPLEMENTATION'] == 'rmw_fastrtps_cpp'
    assert env['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(DEFAULT_DDS_PROFILE)


def test_profile_override_and_missing_profile(tmp_path: Path) -> None:
    """FOOTHOLD_DDS_PROFILE selects another profile; a missing one refuses to start."""
    other = tmp_path / 'robot_net.xml'
    other.write_text('<dds/>')
    env = graph_environment(1, base_env={'FOOTHOLD_DDS_PROFILE': str(other)})
    assert env['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(other)
    with pytest.raises(InputError, match='No ROS process starts without a DDS profile'):
        graph_environment(1, dds_profile=tmp_path / 'missing.xml')
