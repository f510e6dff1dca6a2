"""Short numbered runs of the real graph on a small terrain, and the labels they give.

Shared by the campaign tests that compare datasets (tests/test_reproducible_campaign.py,
tests/test_one_process_graph.py).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import h5py

from process_supervisor.graph import DEFAULT_INSTALL_DIR, RosGraph
from process_supervisor.graph_process import DEFAULT_GRAPH_PROCESS
from process_supervisor.process_group import Command
from process_supervisor.terrains import check_supervisor_rules

TERRAIN_SIZE_PX = 513  # 5.12 m, so the rim shrinks with it
RIM_DIAMETER_M = 3.0
TERRAIN_PARAMETER = 'terrain_file:='
# Short forced runs: the crawl does not cover 1 m in 3 s, so each run ends with no_movement
# 2 s (settle) + 3 s of sim time after its start, with 5-8 footholds.
SHORT_RUNS = (
    '-p',
    f'rim_diameter_m:={RIM_DIAMETER_M}',
    '-p',
    'no_movement_timeout_s:=3.0',
    '-p',
    'no_movement_distance_m:=1.0',
)


class ShortRuns(RosGraph):
    """The real graph with short runs on the small terrain, as three processes or one."""

    def __init__(
        self, graph_process: str = DEFAULT_GRAPH_PROCESS, missing_terrain: Path | None = None
    ) -> None:
        """`missing_terrain`: give the simulator that (absent) terrain file instead."""
        super().__init__(DEFAULT_INSTALL_DIR, graph_process)
        self.missing_terrain = missing_terrain

    def node_commands(self, launch) -> list[Command]:
        """The node commands with short runs (and the simulator's terrain replaced)."""
        commands = []
        for command in super().node_commands(launch):
            argv = command.argv
            if command.name == 'robot_supervisor':
                argv += SHORT_RUNS
            if command.name == 'simulator' and self.missing_terrain is not None:
                missing = f'{TERRAIN_PARAMETER}{self.missing_terrain}'
                argv = tuple(missing if a.startswith(TERRAIN_PARAMETER) else a for a in argv)
            commands.append(Command(command.name, argv))
        return commands

    def check_terrain(self, terrain) -> None:
        """The small terrain fits the small rim."""
        check_supervisor_rules(terrain, rim_diameter_m=RIM_DIAMETER_M)


def collect_argv(terrains: Path, out: Path, domain_id_base: int, *extra: str) -> list[str]:
    """`collect` options of one session of these tests (no planned restarts)."""
    return [
        'collect',
        '--terrains',
        str(terrains),
        '--out',
        str(out),
        '--domain-id-base',
        str(domain_id_base),
        '--max-graph-lifetime',
        'off',
        *extra,
    ]


def labels(campaign: Path, terrains: Path) -> dict[tuple[str, int], tuple[float, float]]:
    """(run, foothold index) -> (foot_slip_m, slip_m) of the dataset `foothold dataset build`
    makes: the ball-centre (default) and the contact-point label."""
    out = campaign.parent / f'{campaign.name}.h5'
    subprocess.run(
        [
            'foothold',
            'dataset',
            'build',
            str(campaign / 'recordings'),
            '--terrains',
            str(terrains),
            '--out',
            str(out),
            '--no-progress',
        ],
        check=True,
        capture_output=True,
    )
    with h5py.File(out, 'r') as h5:
        rows = h5['footholds']
        runs = [r.decode() if isinstance(r, bytes) else str(r) for r in rows['run_id'][()]]
        keys = [(run.split('@')[0], int(i)) for run, i in zip(runs, rows['foothold_index'][()])]
        both = zip(rows['foot_slip_m'][()].tolist(), rows['slip_m'][()].tolist())
        return dict(zip(keys, both))
