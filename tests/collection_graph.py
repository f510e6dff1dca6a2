"""Start the real three-node collection graph (simulator, robot supervisor, recorder)."""

from __future__ import annotations

from pathlib import Path

from ros_graph import GraphHarness

from process_supervisor.graph import DEFAULT_INSTALL_DIR, node_executable


def executable(package: str, name: str) -> Path:
    """Where `ros2 run <package> <name>` finds the node in the colcon install."""
    return node_executable(DEFAULT_INSTALL_DIR, package, name)


def ros_parameters(params: dict[str, object]) -> list[str]:
    """`-p name:=value` pairs for a node's --ros-args."""
    return [arg for name, value in params.items() for arg in ('-p', f'{name}:={value}')]


def start_collection_graph(
    graph: GraphHarness,
    terrain_png: Path,
    out: Path,
    seed: int = 0,
    supervisor_params: dict[str, object] | None = None,
    simulator_params: dict[str, object] | None = None,
    recorder_params: dict[str, object] | None = None,
) -> None:
    """Start the three nodes of one graph; recordings go to `out`, the status to out/.."""
    extra = ros_parameters(simulator_params or {})
    graph.start(
        'simulator',
        [
            executable('foothold_sim', 'simulator'),
            '--ros-args',
            '-p',
            f'terrain_file:={terrain_png}',
            '-p',
            f'seed:={seed}',
            *extra,
        ],
    )
    graph.start(
        'recorder',
        [
            executable('foothold_recorder', 'recorder'),
            '--ros-args',
            '-p',
            f'output_dir:={out}',
            '-p',
            f'terrain_dir:={terrain_png.parent}',
            *ros_parameters(recorder_params or {}),
        ],
    )
    params = {
        'terrain_file': terrain_png,
        'seed': seed,
        'status_file': out.parent / 'status.json',
        **(supervisor_params or {}),
    }
    args = ros_parameters(params)
    graph.start(
        'robot_supervisor',
        [executable('foothold_supervisor', 'robot_supervisor'), '--ros-args', *args],
    )
