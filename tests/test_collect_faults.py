"""Fault injection with real graphs under the process supervisor (docs/process_supervisor.md).

One campaign of two workers on a full-size terrain. Worker 0's simulator and robot supervisor
get a terrain that does not exist, so they exit at once on every start and the worker hits the
failure limit. Worker 1 runs the real graph and meanwhile gets, each mid-run: SIGKILL of the
simulator, of the recorder and of the robot supervisor, then SIGSTOP of the simulator (its sim
time freezes: a hang). The tests check the restart times against the promises, the causes in
the events, every file on disk, and that no Fast DDS file of a dead process is left behind.
"""

from __future__ import annotations

import os
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
from fault_campaign import (
    MissingTerrainFor,
    ShmLeftovers,
    Transition,
    Watcher,
    check_recordings,
    dead_leftovers,
    run_in_progress,
    shm_snapshot,
)

from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from process_supervisor.campaign import RECORDINGS_DIR, Campaign
from process_supervisor.collect import Supervisor
from process_supervisor.config import (
    BackoffPolicy,
    StopEscalation,
    SupervisorConfig,
    WorkerConfig,
)
from process_supervisor.graph import DEFAULT_INSTALL_DIR, RosGraph, sourced_environment
from process_supervisor.graph_process import GraphProcess
from process_supervisor.process_group import find_marked_processes
from process_supervisor.states import WorkerState
from process_supervisor.terrains import find_terrains
from process_supervisor.worker import MARKER_ENV, Worker

S = WorkerState
# Domains of these tests only (the graph harness uses 100-199, campaigns 40+, the soak 80+).
DOMAIN_ID_BASE = 210
FAILING, HEALTHY = 0, 1
TERRAIN_SEED = 21
TERRAIN_ID = 'faults_t0'
MISSING_TERRAIN = 'no_such_terrain.png'
KILL_ORDER = ('simulator', 'recorder', 'robot_supervisor')
HUNG_NODE = 'simulator'

# Knobs of the campaign under test.
TICK_S = 0.1
BACKOFF = BackoffPolicy(initial_s=0.5, factor=2.0, max_s=2.0)
ESCALATION = StopEscalation()  # 15 s SIGINT, 5 s SIGTERM, 5 s SIGKILL: the defaults
# Spawn to sim time > 0: 1-5 s on a quiet machine, 55 s seen at a load average of 9.
START_GRACE_PERIOD_S = 90.0
HANG_TIMEOUT_S = 10.0
# Longer than the hang timeout, so that the frozen sim time is what makes the graph hung.
STUCK_PROCESS_TIMEOUT_S = 30.0
MAX_FAST_FAILURES = 3
# Faults hit RUNNING graphs only, so none counts towards FAILED (as in bench/collect_soak);
# worker 0 never becomes RUNNING (its robot supervisor never writes a status file).
HEALTHY_UPTIME_S = 0.0
SHM_MIN_AGE_S = 2.0  # the default

# Promises asserted, with slack for a test loop descheduled on two shared cores.
SLACK_S = 1.0
DETECT_WITHIN_S = TICK_S + SLACK_S  # an exit is noticed within one tick
TEARDOWN_WITHIN_S = sum(t for _, t in ESCALATION.phases()) + TICK_S + SLACK_S
BACKOFF_LATE_S = TICK_S + SLACK_S  # the restart follows the back-off within one tick
RESTART_WITHIN_S = DETECT_WITHIN_S + TEARDOWN_WITHIN_S + BACKOFF.initial_s + BACKOFF_LATE_S
RUNNING_AGAIN_WITHIN_S = RESTART_WITHIN_S + START_GRACE_PERIOD_S
# The robot supervisor writes its status at least once a wall second (liveness contract).
STATUS_PERIOD_MAX_S = 1.0
# A status written just before SIGSTOP may still show the sim time advance, read a tick later.
SIM_FROZEN_WITHIN_S = STATUS_PERIOD_MAX_S + DETECT_WITHIN_S
SHM_CLEAN_WITHIN_S = SHM_MIN_AGE_S + TICK_S + SLACK_S  # docs: 2.5 s with the default tick
# A bound on each wait of the scenario, far above the promises: the test never hangs.
WAIT_S = 150.0


@dataclass
class Fault:
    """One injected fault and what the watcher saw until the graph was RUNNING again."""

    sig: signal.Signals
    node: str
    pid: int
    instance: int
    run_id: str
    at: float
    stopping_at: float
    gone_at: float
    spawned_at: float
    running_at: float
    sim_advanced_at: float
    shm_tracked: int
    shm_left: ShmLeftovers


@dataclass
class Outcome:
    """Everything the campaign left for the assertions."""

    folder: Path
    failing: str
    healthy: str
    summary: dict[str, Any]
    events: list[dict[str, Any]]
    transitions: list[Transition]
    last_alive: dict[int, float]
    final_states: dict[str, WorkerState]
    faults: list[Fault] = field(default_factory=list)
    final_run_id: str = ''
    shm_tracked: int = 0
    shm_left: ShmLeftovers = ShmLeftovers([], [], 0)
    processes_left: list[int] = field(default_factory=list)
    wall_s: float = 0.0

    def worker_events(self, worker: str, *kinds: str) -> list[dict[str, Any]]:
        """Events of one worker, of the given kinds (all if none given)."""
        return [
            e
            for e in self.events
            if e.get('worker') == worker and (not kinds or e['event'] in kinds)
        ]

    def fault_events(self, fault: Fault, kind: str) -> dict[str, Any]:
        """The one event of that kind of the healthy worker's faulted graph instance."""
        found = [
            e
            for e in self.worker_events(self.healthy, kind)
            if e.get('instance') == fault.instance
        ]
        assert len(found) == 1, (kind, fault, found)
        return found[0]


def _first(transitions: list[Transition], state: WorkerState, since: float) -> float:
    """Time of the first transition into state at or after since."""
    return next(t.at for t in transitions if t.after is state and t.at >= since)


def _inject(
    watcher: Watcher, worker: Worker, node: str, sig: signal.Signals, shm_before: set
) -> Fault:
    """Send sig to one node mid-run; follow the worker until its next graph is RUNNING."""
    watcher.drive(lambda: run_in_progress(worker), WAIT_S, f'a run before {sig.name} {node}')
    watcher.sample_shm()
    instance = worker.instance
    pid = worker.graph_pids()[node]  # our child, not reaped yet: the pid is not reused
    assert worker.monitor is not None and worker.monitor.status is not None
    run_id = worker.monitor.status.current_run_id or ''
    at = time.monotonic()
    os.kill(pid, sig)
    watcher.drive(
        lambda: worker.instance > instance and worker.state is S.RUNNING,
        WAIT_S,
        f'{worker.worker_id} RUNNING again after {sig.name} {node}',
    )
    seen = watcher.of(worker, since=at)
    stopping_at = _first(seen, S.STOPPING, at)
    gone_at = _first(seen, S.BACKOFF, stopping_at)
    spawned_at = _first(seen, S.STARTING, gone_at)
    running_at = _first(seen, S.RUNNING, spawned_at)
    watcher.drive(
        lambda: time.monotonic() >= gone_at + SHM_CLEAN_WITHIN_S,
        WAIT_S,
        'the shm cleanup after the teardown',
    )
    tracked = watcher.shm_files.get((worker.worker_id, instance), set())
    sim_advanced_at = watcher.sim_advanced_at.get((worker.worker_id, instance), float('nan'))
    return Fault(
        sig,
        node,
        pid,
        instance,
        run_id,
        at,
        stopping_at,
        gone_at,
        spawned_at,
        running_at,
        sim_advanced_at,
        len(tracked),
        dead_leftovers(tracked, shm_before),
    )


def _config() -> SupervisorConfig:
    """Two workers with the knobs above."""
    worker = WorkerConfig(
        start_grace_period_s=START_GRACE_PERIOD_S,
        hang_timeout_s=HANG_TIMEOUT_S,
        foothold_stall_timeout_s=None,
        stuck_process_timeout_s=STUCK_PROCESS_TIMEOUT_S,
        max_graph_lifetime_s=None,
        healthy_uptime_s=HEALTHY_UPTIME_S,
        max_fast_failures=MAX_FAST_FAILURES,
        backoff=BACKOFF,
        stop=ESCALATION,
    )
    return SupervisorConfig(
        workers=2,
        domain_id_base=DOMAIN_ID_BASE,
        tick_interval_s=TICK_S,
        seed=5,
        shm_min_age_s=SHM_MIN_AGE_S,
        worker=worker,
    )


def _kill_groups(supervisor: Supervisor) -> None:
    """Last resort when a stop failed: SIGKILL the process groups this test started."""
    for worker in supervisor.workers:
        if worker.graph is not None and worker.graph.pgid is not None:
            try:
                os.killpg(worker.graph.pgid, signal.SIGKILL)
            except ProcessLookupError:
                continue


@pytest.fixture(scope='module')
def terrain_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One full-size terrain (2049 px, 20 m: the default 9.9 m rim fits)."""
    folder = tmp_path_factory.mktemp('fault_terrains')
    save_terrain(generate_terrain(TerrainConfig(), TERRAIN_SEED, TERRAIN_ID), folder)
    return folder


@pytest.fixture(scope='module')
def outcome(tmp_path_factory: pytest.TempPathFactory, terrain_dir: Path) -> Outcome:
    """Run the whole fault campaign once; the tests below assert on what it left."""
    started = time.monotonic()
    folder = tmp_path_factory.mktemp('fault_campaign') / 'campaign'
    # Three processes: the faults hit each node by its own pid.
    builder = MissingTerrainFor(
        RosGraph(DEFAULT_INSTALL_DIR, GraphProcess.THREE), [FAILING], terrain_dir / MISSING_TERRAIN
    )
    shm_before = shm_snapshot()
    campaign = Campaign.open(folder, argv=['test_collect_faults'])
    supervisor = Supervisor(
        campaign,
        _config(),
        find_terrains(terrain_dir),
        terrain_dir=terrain_dir,
        graph_builder=builder,
        dds_profile=None,
        base_env=sourced_environment(DEFAULT_INSTALL_DIR),
    )
    watcher = Watcher(supervisor, TICK_S)
    failing, healthy = supervisor.workers[FAILING], supervisor.workers[HEALTHY]
    faults = []
    try:
        supervisor.start()
        watcher.observe(supervisor, time.monotonic())
        watcher.drive(
            lambda: failing.done and run_in_progress(healthy),
            WAIT_S,
            'worker 0 FAILED and a run on worker 1',
        )
        for node in KILL_ORDER:
            faults.append(_inject(watcher, healthy, node, signal.SIGKILL, shm_before))
        faults.append(_inject(watcher, healthy, HUNG_NODE, signal.SIGSTOP, shm_before))
        watcher.drive(lambda: run_in_progress(healthy), WAIT_S, 'a run after the hang')
        watcher.sample_shm()
        assert healthy.monitor is not None and healthy.monitor.status is not None
        final_run_id = healthy.monitor.status.current_run_id or ''
        summary = supervisor.stop('end of the fault campaign', on_tick=watcher.observe)
    finally:
        if not supervisor.finished:
            try:
                supervisor.stop('test failed', on_tick=watcher.observe)
            finally:
                _kill_groups(supervisor)
                campaign.close()
    campaign.close()
    tracked = watcher.all_shm_files()
    return Outcome(
        folder=folder,
        failing=failing.worker_id,
        healthy=healthy.worker_id,
        summary=summary,
        events=list(supervisor.events.records),
        transitions=watcher.transitions,
        last_alive=watcher.last_alive,
        final_states={w.worker_id: w.state for w in supervisor.workers},
        faults=faults,
        final_run_id=final_run_id,
        shm_tracked=len(tracked),
        shm_left=dead_leftovers(tracked, shm_before),
        processes_left=[
            p.pid for p in find_marked_processes(MARKER_ENV, f'{campaign.campaign_id}:')
        ],
        wall_s=time.monotonic() - started,
    )


def test_sigkill_of_each_node_mid_run_restarts_the_graph_in_time(outcome: Outcome) -> None:
    """Simulator, recorder, robot supervisor in turn: crash noticed, torn down, RUNNING again."""
    kills = outcome.faults[: len(KILL_ORDER)]
    assert [(f.sig, f.node) for f in kills] == [(signal.SIGKILL, n) for n in KILL_ORDER]
    for fault in kills:
        assert fault.run_id, f'{fault.node} was killed with no run in progress'
        assert fault.stopping_at - fault.at <= DETECT_WITHIN_S, fault
        assert fault.gone_at - fault.stopping_at <= TEARDOWN_WITHIN_S, fault
        assert BACKOFF.initial_s - TICK_S <= fault.spawned_at - fault.gone_at, fault
        assert fault.spawned_at - fault.gone_at <= BACKOFF.initial_s + BACKOFF_LATE_S, fault
        assert fault.spawned_at - fault.at <= RESTART_WITHIN_S, fault
        assert fault.running_at - fault.at <= RUNNING_AGAIN_WITHIN_S, fault
        crash = outcome.fault_events(fault, 'crash')
        assert crash['exits'] == [
            {'name': fault.node, 'pid': fault.pid, 'returncode': -9, 'signal': 'SIGKILL'}
        ]
        assert crash['fast'] is False
        stop = outcome.fault_events(fault, 'stop')
        assert stop['cause'] == 'crash' and stop['survivors'] == []
        assert {e['name'] for e in stop['exits']} == {'simulator', 'robot_supervisor', 'recorder'}
    restarts = outcome.worker_events(outcome.healthy, 'restart')
    assert [(r['cause'], r['delay_s']) for r in restarts[: len(KILL_ORDER)]] == [
        ('crash', BACKOFF.initial_s)
    ] * len(KILL_ORDER)


def test_sigstop_of_the_simulator_is_a_hang_and_the_graph_restarts(outcome: Outcome) -> None:
    """Frozen sim time is hung after the hang timeout; the stopped node is gone, graph back."""
    fault = outcome.faults[len(KILL_ORDER)]
    assert (fault.sig, fault.node) == (signal.SIGSTOP, HUNG_NODE) and fault.run_id
    assert fault.sim_advanced_at - fault.at <= SIM_FROZEN_WITHIN_S, fault
    frozen_s = fault.stopping_at - fault.sim_advanced_at
    assert HANG_TIMEOUT_S - TICK_S <= frozen_s <= HANG_TIMEOUT_S + DETECT_WITHIN_S, fault
    hang = outcome.fault_events(fault, 'hang')
    assert 'sim_time_s stuck' in hang['reason'] and hang['fast'] is False
    assert fault.gone_at - fault.stopping_at <= TEARDOWN_WITHIN_S, fault
    stop = outcome.fault_events(fault, 'stop')
    assert stop['cause'] == 'hang' and stop['survivors'] == []
    # The stopped simulator was reaped: SIGCONT let it act on a stop signal (or SIGKILL).
    assert fault.pid in {e['pid'] for e in stop['exits'] if e['name'] == HUNG_NODE}
    assert fault.spawned_at - fault.gone_at <= BACKOFF.initial_s + BACKOFF_LATE_S, fault
    assert fault.running_at - fault.stopping_at <= (
        TEARDOWN_WITHIN_S + BACKOFF.initial_s + BACKOFF_LATE_S + START_GRACE_PERIOD_S
    ), fault
    restart = outcome.worker_events(outcome.healthy, 'restart')[len(KILL_ORDER)]
    assert (restart['cause'], restart['delay_s']) == ('hang', BACKOFF.initial_s)


def test_node_exiting_on_start_hits_the_failure_limit_and_the_other_worker_continues(
    outcome: Outcome,
) -> None:
    """Worker 0: MAX_FAST_FAILURES fast crashes, doubling back-off, FAILED; worker 1 goes on."""
    crashes = outcome.worker_events(outcome.failing, 'crash')
    assert [c['consecutive_fast_failures'] for c in crashes] == list(
        range(1, MAX_FAST_FAILURES + 1)
    )
    assert all(c['fast'] and c['reason'].endswith('during start') for c in crashes), crashes
    for crash in crashes:
        assert crash['exits'], crash
        assert all(
            e['name'] in {'simulator', 'robot_supervisor'} and e['returncode'] == 1
            for e in crash['exits']
        ), crash
    restarts = outcome.worker_events(outcome.failing, 'restart')
    assert [r['delay_s'] for r in restarts] == [
        BACKOFF.delay_s(k) for k in range(1, MAX_FAST_FAILURES)
    ]
    assert len(outcome.worker_events(outcome.failing, 'start')) == MAX_FAST_FAILURES
    assert not outcome.worker_events(outcome.failing, 'running')
    assert len(outcome.worker_events(outcome.failing, 'failed')) == 1
    assert outcome.final_states[outcome.failing] is S.FAILED

    # Each exit noticed within one tick of the process last seen alive; FAILED right after
    # the last teardown.
    mine = [t for t in outcome.transitions if t.worker == outcome.failing]
    starts = outcome.worker_events(outcome.failing, 'start')
    for start, crash in zip(starts, crashes, strict=True):
        spawned_at = next(
            t.at for t in mine if t.after is S.STARTING and t.instance == start['instance']
        )
        noticed_at = next(
            t.at for t in mine if t.after is S.STOPPING and t.instance == start['instance']
        )
        exited = [outcome.last_alive.get(e['pid'], spawned_at) for e in crash['exits']]
        assert noticed_at - max(exited) <= DETECT_WITHIN_S, (crash, noticed_at, exited)
    last_stopping = [t.at for t in mine if t.after is S.STOPPING][-1]
    failed_at = next(t.at for t in mine if t.after is S.FAILED)
    assert failed_at - last_stopping <= TEARDOWN_WITHIN_S

    # The healthy worker was up while worker 0 failed, and collected on after it.
    healthy = [t for t in outcome.transitions if t.worker == outcome.healthy]
    assert not any(t.after is S.FAILED for t in healthy)
    assert not outcome.worker_events(outcome.healthy, 'failed')
    assert all(f.at > failed_at for f in outcome.faults)
    assert len(outcome.worker_events(outcome.healthy, 'running')) == len(outcome.faults) + 1
    assert outcome.summary['workers_failed'] == [outcome.failing]
    assert outcome.summary['restarts_by_cause'] == {
        'crash': len(KILL_ORDER) + MAX_FAST_FAILURES - 1,
        'hang': 1,
    }


def test_every_completed_run_is_whole_and_no_partial_file_has_a_final_name(
    outcome: Outcome,
) -> None:
    """Final names read whole (JSON and MCAP); only the killed recorder's run is partial."""
    found = check_recordings(outcome.folder / RECORDINGS_DIR)
    assert not found.bad_final and not found.stray and not found.unpaired, found
    # The recorder got SIGINT when a sibling was killed, hung or stopped: it closed the run.
    sim_kill, recorder_kill, supervisor_kill, hang = outcome.faults
    closed_on_sigint = {sim_kill.run_id, supervisor_kill.run_id, hang.run_id, outcome.final_run_id}
    assert closed_on_sigint <= found.whole_runs, (closed_on_sigint, found.whole_runs)
    # The SIGKILLed recorder left its run under temporary names only (unless it had ended).
    assert all(Path(h).name.startswith(f'.{recorder_kill.run_id}.') for h in found.hidden), (
        found.hidden
    )
    if recorder_kill.run_id not in found.whole_runs:
        assert found.hidden and not any(recorder_kill.run_id in f for f in found.final_files)
    recordings = outcome.summary['recordings']
    assert recordings['verified'] and recordings['corrupt'] == []
    assert recordings['runs_complete'] == len(found.whole_runs)
    assert outcome.summary['footholds'] > 0


def test_no_fast_dds_file_or_process_of_a_dead_graph_is_left(outcome: Outcome) -> None:
    """Dead graphs' shm files go within the promised time of each teardown and at the end."""
    for fault in outcome.faults:
        assert fault.shm_tracked > 0, f'no Fast DDS file seen for {fault}'
        assert fault.shm_left.unexplained == [], fault
    assert outcome.shm_tracked > 0
    assert outcome.shm_left.unexplained == [], outcome.shm_left
    assert outcome.processes_left == []
    assert outcome.worker_events(outcome.healthy, 'stop')[-1]['survivors'] == []
