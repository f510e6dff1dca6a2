"""`foothold bag export`: a run's bag with the viewer topics added (docs/viewer.md)."""

from __future__ import annotations

import argparse

EXIT_OK = 0


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the `bag` command (with `export`) to the `foothold` CLI."""
    parser = subparsers.add_parser(
        'bag', help='tools for run bags (MCAP)', description='Tools for the bags of recorded runs.'
    )
    commands = parser.add_subparsers(dest='bag_command', required=True)
    export = commands.add_parser(
        'export',
        help='RUN.mcap -> RUN_view.mcap with /tf, /footholds, /terrain, ...',
        description='Copy a run bag and add the viewer topics Foxglove and RViz render '
        '(/tf, /joint_states, /robot_description, /footholds, /terrain), made from its '
        'QuadrupedState stream as the recorder makes them (docs/viewer.md).',
    )
    export.add_argument('bag', metavar='RUN.mcap', help='the bag of one recorded run')
    export.add_argument('--out', required=True, metavar='RUN_view.mcap', help='output bag')
    export.add_argument(
        '--terrains',
        default=None,
        metavar='DIR',
        help='folder with <terrain_id>.png/.json of the run, for the /terrain cloud',
    )
    export.add_argument(
        '--urdf',
        default=None,
        metavar='FILE',
        help="the robot's URDF (default: the simulator's robot, foothold_sim.robot_description)",
    )
    export.set_defaults(func=_run_export)
    return parser


# Errors are raised, not printed: the `foothold` shell turns them into one line and exit 2.
def _run_export(args: argparse.Namespace) -> int:
    from foothold_recorder.bag_export import export_viewer_bag

    report = export_viewer_bag(args.bag, args.out, terrains=args.terrains, urdf_file=args.urdf)
    print(report.summary())
    return EXIT_OK
