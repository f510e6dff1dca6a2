"""`collect` command: refuse bad input, then run a supervised campaign until done or stopped."""

from __future__ import annotations

import argparse
import contextlib
import secrets
import sys
from pathlib import Path
from typing import Any

from rich.console import Console

from process_supervisor.campaign import Campaign
from process_supervisor.collect import stop_on_signals
from process_supervisor.config import (
    DEFAULT_BACKOFF_INITIAL_S,
    DEFAULT_BACKOFF_MAX_S,
    DEFAULT_DOMAIN_ID_BASE,
    DEFAULT_FOOTHOLD_STALL_TIMEOUT_S,
    DEFAULT_HANG_TIMEOUT_S,
    DEFAULT_MAX_FAST_FAILURES,
    DEFAULT_MAX_GRAPH_LIFETIME_S,
    DEFAULT_RUNS_PER_GRAPH,
    DEFAULT_SHM_DIR,
    DEFAULT_SIGINT_TIMEOUT_S,
    DEFAULT_START_GRACE_PERIOD_S,
    BackoffPolicy,
    RestartPolicy,
    StopEscalation,
    SupervisorConfig,
    TerrainOrder,
    WorkerConfig,
    format_duration,
    parse_duration,
)
from process_supervisor.disk import megabytes
from process_supervisor.errors import ConfigError, ProcessSupervisorError
from process_supervisor.graph import (
    DEFAULT_INSTALL_DIR,
    GraphBuilder,
    RosGraph,
    resolve_dds_profile,
    sourced_environment,
)
from process_supervisor.graph_process import DEFAULT_GRAPH_PROCESS, GraphProcess
from process_supervisor.preflight import estimate_disk, runs_left
from process_supervisor.progress import ProgressView, format_event
from process_supervisor.ray_backend import (
    add_ray_arguments,
    backend_supervisor,
    ray_config_from_args,
)
from process_supervisor.run_plan import numbered_runs_seed
from process_supervisor.summary import print_summary
from process_supervisor.terrain_choice import TerrainFile
from process_supervisor.terrains import (
    DEFAULT_TERRAIN_COUNT,
    generate_default_terrains,
    load_terrain_set,
)

PROG = 'foothold collect'
EXIT_OK = 0
EXIT_WORKER_FAILED = 1
EXIT_BAD_INPUT = 2
SEED_RANGE = 2**31
_OFF = ('off', 'none', '0')


def _duration(text: str) -> float:
    """argparse type: '90s', '30m', '8h'."""
    try:
        return parse_duration(text)
    except ConfigError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _optional_duration(text: str) -> float | None:
    """argparse type: a duration, or off/none/0 to disable."""
    return None if text.strip().lower() in _OFF else _duration(text)


def add_collect_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of `collect` (defaults as in docs/process_supervisor.md)."""
    add = parser.add_argument
    add(
        '--terrains',
        type=Path,
        help='folder of <id>.png + <id>.json terrains (default: a'
        f' set of {DEFAULT_TERRAIN_COUNT} generated into <out>/terrains)',
    )
    add('--out', type=Path, required=True, help='campaign folder (new, or earlier to resume)')
    add('--workers', type=int, default=1, help='graphs run in parallel (default 1)')
    add(
        '--duration',
        type=_duration,
        help='campaign length, e.g. 8h (default: until Ctrl-C, or until the --runs are done)',
    )
    add(
        '--runs',
        type=int,
        help="numbered runs 0..N-1 instead of a duration: run i's terrain"
        ' and placement come from (--seed, i), so a repetition gives the same footholds',
    )
    add(
        '--free-running',
        action='store_true',
        help='let the simulator run ahead of the robot supervisor (no lockstep; runs then'
        ' depend on CPU timing)',
    )
    add(
        '--explore-radius-m',
        type=float,
        default=0.0,
        help="send each swing to a seeded random candidate of the foothold selector's grid"
        ' within this radius of the nominal foothold, passing its reach and support filters'
        " (data from where a planner would step; at most the selector's reach, 0.15 m;"
        ' default 0: nominal footholds)',
    )
    add(
        '--graph-process',
        choices=[g.value for g in GraphProcess],
        default=DEFAULT_GRAPH_PROCESS.value,
        help='three: simulator, robot supervisor and recorder as 3 processes; one: the same'
        f' nodes in one process (collection_graph) (default {DEFAULT_GRAPH_PROCESS.value})',
    )
    add(
        '--no-viewer-topics',
        action='store_true',
        help='record bags without the viewer topics (/tf, /joint_states, /robot_description,'
        ' /footholds, /terrain, /foothold_scores): smaller bags, less recorder CPU'
        ' (docs/viewer.md)',
    )
    add(
        '--bag-states',
        action='store_true',
        help='write the /quadruped_state stream into every bag too, so that a bag alone replays'
        ' and rebuilds its run (about 55 kB more per foothold; docs/recording_format.md)',
    )
    add(
        '--runs-per-graph',
        type=int,
        default=DEFAULT_RUNS_PER_GRAPH,
        help=f'numbered runs one graph is given (default {DEFAULT_RUNS_PER_GRAPH})',
    )
    add(
        '--max-graph-lifetime',
        type=_optional_duration,
        default=DEFAULT_MAX_GRAPH_LIFETIME_S,
        help=f'planned graph restart (default {format_duration(DEFAULT_MAX_GRAPH_LIFETIME_S)};'
        ' off to disable)',
    )
    add(
        '--hang-timeout',
        type=_duration,
        default=DEFAULT_HANG_TIMEOUT_S,
        help=f'sim time must advance within this (default {DEFAULT_HANG_TIMEOUT_S:g}s)',
    )
    add(
        '--foothold-stall-timeout',
        type=_optional_duration,
        default=DEFAULT_FOOTHOLD_STALL_TIMEOUT_S,
        help=f'a new foothold within this (default {DEFAULT_FOOTHOLD_STALL_TIMEOUT_S:g}s; off)',
    )
    add(
        '--start-grace-period',
        type=_duration,
        default=DEFAULT_START_GRACE_PERIOD_S,
        help=f'simulation running (status file) within this'
        f' (default {DEFAULT_START_GRACE_PERIOD_S:g}s)',
    )
    add('--seed', type=int, help='campaign seed (default: random, logged)')
    add(
        '--terrain-order',
        choices=[o.value for o in TerrainOrder],
        default=TerrainOrder.ROUND_ROBIN.value,
    )
    add('--install', type=Path, default=DEFAULT_INSTALL_DIR, help='colcon install prefix')
    add(
        '--dds-profile',
        type=Path,
        help='Fast DDS XML profile (default: $FOOTHOLD_DDS_PROFILE'
        ' or the loopback profile shipped with process_supervisor)',
    )
    add(
        '--domain-id-base',
        type=int,
        default=DEFAULT_DOMAIN_ID_BASE,
        help=f'worker i uses ROS_DOMAIN_ID base + i (default {DEFAULT_DOMAIN_ID_BASE})',
    )
    add(
        '--restart-policy',
        choices=[p.value for p in RestartPolicy],
        default=RestartPolicy.ALWAYS.value,
    )
    add(
        '--max-fast-failures',
        type=int,
        default=DEFAULT_MAX_FAST_FAILURES,
        help=f'fast consecutive failures before FAILED (default {DEFAULT_MAX_FAST_FAILURES})',
    )
    add('--backoff-initial', type=_duration, default=DEFAULT_BACKOFF_INITIAL_S)
    add('--backoff-max', type=_duration, default=DEFAULT_BACKOFF_MAX_S)
    add(
        '--sigint-timeout',
        type=_duration,
        default=DEFAULT_SIGINT_TIMEOUT_S,
        help='time a graph gets after SIGINT before SIGTERM',
    )
    add('--shm-dir', type=Path, default=DEFAULT_SHM_DIR)
    add_ray_arguments(parser)


def config_from_args(args: argparse.Namespace) -> SupervisorConfig:
    """The resolved config of a campaign from parsed options."""
    worker = WorkerConfig(
        start_grace_period_s=args.start_grace_period,
        hang_timeout_s=args.hang_timeout,
        foothold_stall_timeout_s=args.foothold_stall_timeout,
        max_graph_lifetime_s=args.max_graph_lifetime,
        max_fast_failures=args.max_fast_failures,
        restart_policy=RestartPolicy(args.restart_policy),
        backoff=BackoffPolicy(initial_s=args.backoff_initial, max_s=args.backoff_max),
        stop=StopEscalation(sigint_timeout_s=args.sigint_timeout),
    )
    seed = args.seed if args.seed is not None else secrets.randbelow(SEED_RANGE)
    return SupervisorConfig(
        workers=args.workers,
        domain_id_base=args.domain_id_base,
        duration_s=args.duration,
        runs=args.runs,
        runs_per_graph=args.runs_per_graph,
        lockstep=not args.free_running,
        explore_radius_m=args.explore_radius_m,
        terrain_order=TerrainOrder(args.terrain_order),
        seed=seed,
        shm_dir=args.shm_dir,
        worker=worker,
    )


def run_collect(args: argparse.Namespace, *, graph_builder: GraphBuilder | None = None) -> int:
    """Run `collect`; 0 done, 1 a worker FAILED, 2 bad input (nothing started)."""
    console = Console(log_path=False)
    # Nodes run in their graph's own folder: every path they get must be absolute.
    args.out = args.out.absolute()
    args.install = args.install.absolute()
    if args.terrains is not None:
        args.terrains = args.terrains.absolute()
    try:
        config = config_from_args(args)
        if getattr(args, 'backend', 'local') == 'ray':
            ray_config_from_args(args)  # bad --ray-* flags: refused before the campaign folder
        terrains = load_terrain_set(args.terrains) if args.terrains is not None else None
        builder = graph_builder or RosGraph(
            args.install,
            args.graph_process,
            viewer_topics=not args.no_viewer_topics,
            bag_states=args.bag_states,
        )
        check = getattr(builder, 'check', None)
        if check is not None:
            check()
        check_terrain = getattr(builder, 'check_terrain', None)  # stand-ins have no rules
        if check_terrain is not None:
            for terrain in terrains or ():
                check_terrain(terrain)
        dds_profile = resolve_dds_profile(args.dds_profile)
        base_env = sourced_environment(args.install) if isinstance(builder, RosGraph) else None
        campaign = Campaign.open(args.out, argv=sys.argv, echo=_echo(console))
    except ProcessSupervisorError as err:
        print(f'{PROG}: error: {err}', file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        config = numbered_runs_seed(config, campaign, given=args.seed is not None)
    except ProcessSupervisorError as err:
        campaign.close()
        print(f'{PROG}: error: {err}', file=sys.stderr)
        return EXIT_BAD_INPUT
    refused = _preflight(config, campaign, terrains, console, getattr(args, 'bag_states', False))
    if refused is not None:
        campaign.discard_session()
        return refused
    with campaign, contextlib.ExitStack() as backend:
        try:
            if terrains is None:
                console.print(
                    f'no --terrains: generating {DEFAULT_TERRAIN_COUNT} terrains into'
                    f' {campaign.terrains_dir} (a few seconds each)'
                )
                terrain_dir = generate_default_terrains(
                    campaign.terrains_dir, seed=config.seed, campaign_id=campaign.campaign_id
                )
                terrains = load_terrain_set(terrain_dir)
            else:
                terrain_dir = args.terrains
            supervisor = backend_supervisor(
                args,
                backend,
                campaign,
                config,
                terrains,
                terrain_dir=terrain_dir,
                graph_builder=builder,
                dds_profile=dds_profile,
                base_env=base_env,
            )
        except ProcessSupervisorError as err:
            print(f'{PROG}: error: {err}', file=sys.stderr)
            return EXIT_BAD_INPUT
        console.print(
            f'campaign {campaign.folder} session {campaign.session_id}, seed'
            f' {config.seed}, {config.workers} worker(s); Ctrl-C stops cleanly'
        )
        with (
            stop_on_signals(supervisor, console.print),
            ProgressView(console, config.duration_s) as view,
        ):
            supervisor.start()
            try:
                reason = supervisor.run_for(config.duration_s, on_tick=view)
            except BaseException as err:
                # Even on a bug, the graphs get SIGINT first and the summary is written.
                supervisor.stop(f'supervisor error: {err!r}')
                raise
            summary = supervisor.stop(reason, on_tick=view)
        print_summary(summary, console)
        disk_full = getattr(supervisor, 'disk_full', None)
        if disk_full is not None:
            removed = megabytes(supervisor.partial_bytes_removed)
            print(
                f'{PROG}: error: the disk is full, {disk_full}: the run in progress was'
                f' discarded and its hidden files removed ({removed}), the runs recorded before'
                ' are kept; free space, then run the same command to resume',
                file=sys.stderr,
            )
            return EXIT_WORKER_FAILED
        failed = [w.worker_id for w in supervisor.workers if w.state.value == 'FAILED']
        return EXIT_WORKER_FAILED if failed else EXIT_OK


def _preflight(
    config: SupervisorConfig,
    campaign: Campaign,
    terrains: list[TerrainFile] | None,
    console: Console,
    bag_states: bool = False,
) -> int | None:
    """An exit code if the session must not start (nothing left to do, disk too small);
    `bag_states`: the bags hold the state stream too (a larger estimate)."""
    known = terrains
    if known is None and campaign.terrains_dir.is_dir():
        with contextlib.suppress(ProcessSupervisorError):  # generated ones: checked at start
            known = load_terrain_set(campaign.terrains_dir)
    left = runs_left(config, campaign, known or [])
    if config.runs is not None and left == 0:
        console.print(
            f'all {config.runs} numbered runs are recorded in {campaign.folder}: nothing to do'
            ' (no session added; summary.json stays as it is)'
        )
        return EXIT_OK
    estimate = estimate_disk(config, campaign, left, bag_states)
    if estimate is not None and estimate.short:
        print(
            f'{PROG}: error: not enough free space in {campaign.folder}: the campaign'
            f' {estimate.describe()}; free space, pass --out on a larger disk, or ask for fewer'
            ' --runs or a shorter --duration',
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    if estimate is not None and estimate.tight:
        console.print(
            f'warning: the disk is tight: the campaign {estimate.describe()}; if it fills, the'
            ' campaign stops and keeps every run recorded before'
        )
    return None


def _echo(console: Console) -> Any:
    """Event callback printing the events worth a line."""

    def echo(record: dict[str, Any]) -> None:
        line = format_event(record)
        if line is not None:
            console.log(line, highlight=False)

    return echo


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add `collect` to a CLI's subparsers; the command runs via args.func(args)."""
    parser = subparsers.add_parser(
        'collect',
        help='run a supervised data-collection campaign',
        description='Spawn N simulation graphs, watch them from outside ROS, restart them on'
        ' crash, hang or after a maximum lifetime, pick the terrain of every start.',
    )
    add_collect_arguments(parser)
    parser.set_defaults(func=run_collect)
    return parser


def main(argv: list[str] | None = None, *, graph_builder: GraphBuilder | None = None) -> int:
    """Stand-alone entry point: `python -m process_supervisor collect ...`."""
    parser = argparse.ArgumentParser(prog='process_supervisor')
    subparsers = parser.add_subparsers(dest='command', required=True)
    register(subparsers)
    args = parser.parse_args(argv)
    return run_collect(args, graph_builder=graph_builder)
