"""The collection graph in one process (`foothold collect --graph-process one`).

Real graphs on a small generated terrain with short runs, under the process supervisor: the
one process is watched like the three. A SIGKILL is a crash whose reason names the process
and its log, the graph restarts, a stop needs SIGINT only and the recorder closes the run in
progress into a whole JSON + MCAP pair; a node that refuses its start parameters makes the
process exit 1 with that node's message as the reason. (Equal labels of both modes: see
tests/test_reproducible_campaign.py.)
"""

from __future__ import annotations

import os
import signal
import time
from dataclasses import replace
from pathlib import Path

import pytest
from fault_campaign import run_in_progress

from foothold_msgs_py.run_files import RECORDING_SUFFIX
from foothold_recorder.recording import read_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.short_runs import (
    TERRAIN_SIZE_PX,
    ShortRuns,
)
from foothold_testing.supervision import drive
from process_supervisor.campaign import Campaign
from process_supervisor.cli import main as collect_main
from process_supervisor.collect import Supervisor
from process_supervisor.config import (
    BackoffPolicy,
    RestartPolicy,
    StopEscalation,
    SupervisorConfig,
    WorkerConfig,
)
from process_supervisor.graph import DEFAULT_INSTALL_DIR, RosGraph, sourced_environment
from process_supervisor.graph_process import COMPOSED_GRAPH
from process_supervisor.process_group import find_marked_processes
from process_supervisor.terrains import find_terrains
from process_supervisor.verify import verify_recordings
from process_supervisor.worker import MARKER_ENV

# Domains of this test only (faults 210+, reproducible 216+, graph harness 100-199).
DOMAIN_ID_BASE = 224
RUNS = 3
SEED = 7
COMPOSED = COMPOSED_GRAPH[0]
TERRAIN_PARAMETER = 'terrain_file:='
TICK_S = 0.1
# Spawn to sim time > 0 takes seconds; far more on a loaded 2-core machine.
START_GRACE_PERIOD_S = 90.0
WAIT_S = 150.0  # bound of every wait below; a passing test returns as soon as it can
WORKER = WorkerConfig(
    start_grace_period_s=START_GRACE_PERIOD_S,
    hang_timeout_s=60.0,
    foothold_stall_timeout_s=None,
    max_graph_lifetime_s=None,
    healthy_uptime_s=0.0,
    backoff=BackoffPolicy(initial_s=0.2, factor=2.0, max_s=1.0),
    stop=StopEscalation(),  # 15 s SIGINT before SIGTERM: a clean stop needs SIGINT only
)


@pytest.fixture(scope='module')
def terrains(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp('one_process') / 'terrains'
    save_terrain(generate_terrain(TerrainConfig(size_px=TERRAIN_SIZE_PX), seed=11), folder)
    return folder


def test_graph_process_option_checks_the_composed_executable(terrains, tmp_path, capsys) -> None:
    argv = ['collect', '--terrains', str(terrains), '--out', str(tmp_path / 'c')]
    argv += ['--graph-process', 'one', '--install', str(tmp_path / 'no_install')]
    assert collect_main(argv) == 2
    assert f'foothold_supervisor/lib/foothold_supervisor/{COMPOSED}' in capsys.readouterr().err


def supervisor_for(terrains: Path, out: Path, builder: RosGraph, **worker) -> Supervisor:
    """One worker of real graphs built by `builder`, endless runs."""
    config = SupervisorConfig(
        workers=1,
        domain_id_base=DOMAIN_ID_BASE,
        tick_interval_s=TICK_S,
        seed=3,
        worker=replace(WORKER, **worker),
    )
    return Supervisor(
        Campaign.open(out, argv=['test_one_process_graph']),
        config,
        find_terrains(terrains),
        terrain_dir=terrains,
        graph_builder=builder,
        dds_profile=None,
        base_env=sourced_environment(DEFAULT_INSTALL_DIR),
    )


def stopped(supervisor: Supervisor) -> dict:
    """Stop the campaign (SIGINT first, escalating) and return its summary."""
    try:
        return supervisor.stop('end of test')
    finally:
        supervisor.campaign.close()


def test_sigkill_is_a_crash_and_a_stop_closes_the_run_in_progress(terrains, tmp_path) -> None:
    supervisor = supervisor_for(terrains, tmp_path / 'c', ShortRuns('one'))
    worker = supervisor.workers[0]
    try:
        supervisor.start()
        drive(supervisor, lambda: run_in_progress(worker), WAIT_S)
        pid = worker.graph_pids()[COMPOSED]
        os.kill(pid, signal.SIGKILL)
        drive(supervisor, lambda: worker.instance == 2 and run_in_progress(worker), WAIT_S)
        assert worker.monitor is not None and worker.monitor.status is not None
        run_id = worker.monitor.status.current_run_id
        stop_began = time.monotonic()
    finally:
        summary = stopped(supervisor)
    crash = supervisor.events.of_kind('crash')[0]
    assert f'{COMPOSED} (pid {pid}) was killed by SIGKILL' in crash['reason']
    log = Path(crash['reason'].rsplit('(log ', 1)[1].rstrip(')'))
    assert log.name == f'{COMPOSED}.log' and log.is_file()
    assert '[robot_supervisor]' in log.read_text()  # every node logs into the one log
    last = supervisor.events.of_kind('stop')[-1]
    assert last['signals'] == ['SIGINT']
    assert [(e['name'], e['returncode']) for e in last['exits']] == [(COMPOSED, 0)]
    assert time.monotonic() - stop_began < WAIT_S
    recordings = tmp_path / 'c' / 'recordings'
    closed = next(recordings.rglob(f'{run_id}{RECORDING_SUFFIX}'))
    assert read_recording(closed).meta.stop_reason == 'shutdown'
    report = verify_recordings(recordings)
    assert report.verified and not report.unpaired, report
    assert report.runs_complete >= 1 and summary['footholds'] > 0
    assert report.partial_files  # the run SIGKILL cut short never got a final name
    assert not find_marked_processes(MARKER_ENV, f'{supervisor.campaign.campaign_id}:')


def test_a_refused_start_parameter_is_a_crash_with_the_nodes_message(terrains, tmp_path) -> None:
    missing = tmp_path / 'no_such_terrain.png'
    builder = ShortRuns('one', missing_terrain=missing)
    supervisor = supervisor_for(
        terrains, tmp_path / 'c', builder, restart_policy=RestartPolicy.NEVER
    )
    worker = supervisor.workers[0]
    try:
        supervisor.start()
        drive(supervisor, lambda: worker.done, WAIT_S)
    finally:
        stopped(supervisor)
    crash = supervisor.events.of_kind('crash')[0]
    assert f'{COMPOSED} (pid ' in crash['reason']
    assert 'exited with code 1: simulator: ' in crash['reason']
    assert missing.stem in crash['reason']
    assert f'{COMPOSED}.log)' in crash['reason']
