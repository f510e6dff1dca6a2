"""The three node commands of one ROS graph and the environment every node runs in."""

from __future__ import annotations

import os
import subprocess
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from process_supervisor.errors import InputError
from process_supervisor.graph_process import (
    COMPOSED_GRAPH,
    DEFAULT_GRAPH_PROCESS,
    GraphProcess,
    composed_command,
)
from process_supervisor.process_group import Command
from process_supervisor.ros_environment import (
    DDS_PROFILE_OVERRIDE_VARIABLE,
    DEFAULT_DDS_PROFILE,
    dds_profile_path,
    ros_environment,
)
from process_supervisor.terrain_choice import TerrainFile
from process_supervisor.terrains import check_recorder_rules, check_supervisor_rules

# The colcon install the user sourced (env.sh sources the checkout's), else the checkout's
# install seen from the folder the command runs in; `--install` says it explicitly.
COLCON_PREFIX_VARIABLE = 'COLCON_PREFIX_PATH'
DEFAULT_INSTALL_DIR = Path(
    (os.environ.get(COLCON_PREFIX_VARIABLE) or 'ros2_ws/install').split(os.pathsep)[0]
)
__all__ = [
    'DEFAULT_DDS_PROFILE',
    'DEFAULT_INSTALL_DIR',
    'GraphLaunch',
    'RosGraph',
    'graph_environment',
    'resolve_dds_profile',
    'ros_graph_commands',
]
# Nodes run as fast as the CPU allows; the robot supervisor owns the simulation speed.
SIM_REAL_TIME_FACTOR = 0.0
# (node name, package, executable) of a graph, in spawn order.
GRAPH_NODES = (
    ('simulator', 'foothold_sim', 'simulator'),
    ('robot_supervisor', 'foothold_supervisor', 'robot_supervisor'),
    ('recorder', 'foothold_recorder', 'recorder'),
)
# Set by colcon's setup scripts; tells whether the workspace is already sourced.
COLCON_PREFIX_ENV = 'COLCON_PREFIX_PATH'
_SOURCE_TIMEOUT_S = 60.0


@dataclass(frozen=True)
class GraphLaunch:
    """Everything a graph start needs to know: where it writes, what it simulates."""

    worker_id: str
    worker_index: int
    instance: int
    domain_id: int
    terrain: TerrainFile
    terrain_dir: Path
    seed: int
    graph_dir: Path
    status_file: Path
    recordings_dir: Path
    # Numbered runs of this graph ('0,3,6', the robot supervisor's `runs`); '': endless runs.
    runs: str = ''
    lockstep: bool = True  # simulator and robot supervisor in lockstep (docs/simulator.md)
    explore_radius_m: float = 0.0  # the simulator's explore_radius_m; 0: nominal footholds


GraphBuilder = Callable[[GraphLaunch], Sequence[Command]]


def node_executable(install_dir: Path, package: str, executable: str) -> Path:
    """Where colcon installs an ament_python console script: <install>/<pkg>/lib/<pkg>/<exe>."""
    return install_dir / package / 'lib' / package / executable


def ros_graph_commands(
    launch: GraphLaunch,
    install_dir: Path = DEFAULT_INSTALL_DIR,
    viewer_topics: bool = True,
    bag_states: bool = False,
) -> list[Command]:
    """The simulator, robot supervisor and recorder commands of one graph start.

    `viewer_topics` False: bags without /tf, /footholds, ... (docs/viewer.md); `bag_states`
    True: bags with the /quadruped_state stream too (docs/recording_format.md).
    """
    exe = {name: str(node_executable(install_dir, pkg, ex)) for name, pkg, ex in GRAPH_NODES}
    terrain = str(launch.terrain.png)
    lockstep = 'true' if launch.lockstep else 'false'
    return [
        Command(
            'simulator',
            (
                exe['simulator'],
                '--ros-args',
                '-p',
                f'terrain_file:={terrain}',
                '-p',
                f'real_time_factor:={SIM_REAL_TIME_FACTOR}',
                '-p',
                f'seed:={launch.seed}',
                '-p',
                f'lockstep:={lockstep}',
                # Only when exploring: the commands of a nominal campaign stay as they were.
                *(
                    ('-p', f'explore_radius_m:={launch.explore_radius_m!r}')
                    if launch.explore_radius_m > 0
                    else ()
                ),
            ),
        ),
        Command(
            'robot_supervisor',
            (
                exe['robot_supervisor'],
                '--ros-args',
                '-p',
                f'terrain_file:={terrain}',
                '-p',
                f'seed:={launch.seed}',
                '-p',
                f'status_file:={launch.status_file}',
                '-p',
                f'lockstep:={lockstep}',
                '-p',
                f'runs:="{launch.runs}"',  # quoted: '5' alone would parse as an integer
            ),
        ),
        Command(
            'recorder',
            (
                exe['recorder'],
                '--ros-args',
                '-p',
                f'output_dir:={launch.recordings_dir}',
                '-p',
                f'terrain_dir:={launch.terrain_dir}',
                '-p',
                f'reproducible:={"true" if launch.runs else "false"}',
                '-p',
                f'viewer_topics:={"true" if viewer_topics else "false"}',
                *(('-p', 'bag_states:=true') if bag_states else ()),
            ),
        ),
    ]


class RosGraph:
    """GraphBuilder for the real nodes of a colcon install, as three processes or one."""

    def __init__(
        self,
        install_dir: Path = DEFAULT_INSTALL_DIR,
        graph_process: GraphProcess | str = DEFAULT_GRAPH_PROCESS,
        viewer_topics: bool = True,
        bag_states: bool = False,
    ) -> None:
        """Use the executables under install_dir; `graph_process` one or three (graph_process);
        `viewer_topics` False records bags without the viewer topics, `bag_states` True bags
        with the state stream."""
        self.install_dir = Path(install_dir)
        self.graph_process = GraphProcess(graph_process)
        self.viewer_topics = viewer_topics
        self.bag_states = bag_states

    def node_commands(self, launch: GraphLaunch) -> list[Command]:
        """The three node commands of this start (composed into one by __call__ if asked)."""
        return ros_graph_commands(launch, self.install_dir, self.viewer_topics, self.bag_states)

    def __call__(self, launch: GraphLaunch) -> list[Command]:
        """The commands for this start: the three nodes, or the one composed graph."""
        commands = self.node_commands(launch)
        if self.graph_process is GraphProcess.ONE:
            _, pkg, exe = COMPOSED_GRAPH
            return [composed_command(commands, node_executable(self.install_dir, pkg, exe))]
        return commands

    def check(self) -> None:
        """Refuse a missing or unbuilt install before anything starts."""
        executables = [COMPOSED_GRAPH] if self.graph_process is GraphProcess.ONE else GRAPH_NODES
        missing = [
            str(path)
            for _, pkg, exe in executables
            if not os.access(path := node_executable(self.install_dir, pkg, exe), os.X_OK)
        ]
        if missing:
            raise InputError(
                f'node executables missing or not executable: {", ".join(missing)}; build the'
                f' workspace (make setup, or colcon build in ros2_ws) or pass --install'
            )

    def check_terrain(self, terrain: TerrainFile) -> None:
        """Refuse a terrain its robot supervisor or recorder would refuse (rim, margins, id)."""
        check_recorder_rules(terrain)
        check_supervisor_rules(terrain)


def _with_profile(base_env: Mapping[str, str] | None, dds_profile: Path | None) -> dict[str, str]:
    """base_env (default os.environ) with an explicit profile as the documented override."""
    env = dict(os.environ if base_env is None else base_env)
    if dds_profile is not None:
        env[DDS_PROFILE_OVERRIDE_VARIABLE] = str(Path(dds_profile).absolute())
    return env


def resolve_dds_profile(
    dds_profile: Path | None = None, base_env: Mapping[str, str] | None = None
) -> Path:
    """The Fast DDS profile to use: the argument, else $FOOTHOLD_DDS_PROFILE, else the repo's."""
    try:
        return dds_profile_path(_with_profile(base_env, dds_profile))
    except InputError as err:
        message = f'{err} No ROS process starts without a DDS profile (it keeps DDS on loopback).'
        raise InputError(message) from err


def graph_environment(
    domain_id: int,
    *,
    dds_profile: Path | None = None,
    base_env: Mapping[str, str] | None = None,
) -> dict[str, str]:
    """Environment of every node of one graph: inherited, plus its domain and DDS settings."""
    resolve_dds_profile(dds_profile, base_env)  # refuse a missing profile with our message
    # ROS_DOMAIN_ID, FASTRTPS_DEFAULT_PROFILES_FILE, RMW_IMPLEMENTATION: the project's one
    # definition of a ROS process environment.
    env = ros_environment(domain_id, _with_profile(base_env, dds_profile))
    # Logs land in files: flush them as they come, without colour codes.
    env['PYTHONUNBUFFERED'] = '1'
    env['RCUTILS_COLORIZED_OUTPUT'] = '0'
    return env


def sourced_environment(
    install_dir: Path, base_env: Mapping[str, str] | None = None
) -> dict[str, str]:
    """base_env with <install>/setup.bash sourced once, unless that install is already sourced."""
    env = dict(os.environ if base_env is None else base_env)
    install = Path(install_dir).resolve()
    if str(install) in env.get(COLCON_PREFIX_ENV, '').split(os.pathsep):
        return env
    setup = install / 'setup.bash'
    if not setup.is_file():
        raise InputError(f'{setup} not found: build the workspace (make setup) or pass --install')
    script = f'source "{setup}" >/dev/null 2>&1 && env -0'
    try:
        out = subprocess.run(
            ['bash', '-c', script],
            env=env,
            capture_output=True,
            check=True,
            timeout=_SOURCE_TIMEOUT_S,
        ).stdout
    except (OSError, subprocess.SubprocessError) as err:
        raise InputError(f'sourcing {setup} failed ({err}); source env.sh and retry') from err
    pairs = (item.split('=', 1) for item in out.decode().split('\0') if '=' in item)
    return {key: value for key, value in pairs}
