"""--backend ray on a real two-node Ray cluster on this machine (ray.cluster_utils.Cluster).

One cluster serves the whole module (starting one costs seconds). Graphs are the stand-ins:
the point is the actors, the transfer of runs and the faults, not ROS.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

import pytest
import ray  # pinned in requirements.lock: a missing Ray fails these tests, never skips them
from ray.cluster_utils import Cluster

from foothold_testing.stand_in import StandInGraph
from foothold_testing.supervision import FAST, gone
from process_supervisor.campaign import EVENTS_FILE, Campaign, read_events
from process_supervisor.config import SupervisorConfig
from process_supervisor.graph import DEFAULT_DDS_PROFILE
from process_supervisor.process_group import find_marked_processes
from process_supervisor.ray_actor import restore_child_signals
from process_supervisor.ray_backend import (
    SUBREAPER_ENV,
    RayBackendConfig,
    RaySupervisor,
)
from process_supervisor.terrains import find_terrains
from process_supervisor.worker import MARKER_ENV

OBJECT_STORE_BYTES = 80 * 1024 * 1024
# Dead nodes are noticed within about 5 s; a raylet starved by a loaded machine is not.
FAST_HEALTH_CHECKS = {'health_check_period_ms': 1000, 'health_check_failure_threshold': 5}
# Ray gives a raylet a fixed 30 s to register; on two busy cores that can pass once.
CLUSTER_START_ATTEMPTS = 2
WAIT_S = 150.0  # actors start in seconds on an idle machine; a cold, shared 2-core one is slow
TICK_S = 0.1
DOMAIN_BASE = 150


@pytest.fixture(scope='module')
def cluster() -> Iterator[tuple[Cluster, object]]:
    """Head and one more node, one CPU each; the driver (this process) is connected."""
    subreaper_before = os.environ.get(SUBREAPER_ENV)
    os.environ[SUBREAPER_ENV] = 'true'  # read by the raylets started below
    node_args = {'num_cpus': 1, 'object_store_memory': OBJECT_STORE_BYTES}
    for attempt in range(1, CLUSTER_START_ATTEMPTS + 1):
        cluster = Cluster()
        try:
            cluster.add_node(
                **node_args, include_dashboard=False, _system_config=FAST_HEALTH_CHECKS
            )
            second = cluster.add_node(**node_args)
            break
        except Exception:  # noqa: BLE001 - Ray's startup timeout is a bare Exception
            cluster.shutdown()
            if attempt == CLUSTER_START_ATTEMPTS:
                raise
    ray.init(address=cluster.address, log_to_driver=False)
    restore_child_signals()  # or every later test in this process reads exit codes as 0
    yield cluster, second
    ray.shutdown()
    cluster.shutdown()
    if subreaper_before is None:
        os.environ.pop(SUBREAPER_ENV, None)


@pytest.fixture
def open_ray_supervisor(
    tmp_path: Path,
    terrain_dir: Path,
    cluster: tuple[Cluster, object],
    request: pytest.FixtureRequest,
) -> Callable[..., RaySupervisor]:
    """A RaySupervisor on stand-in graphs, stopped at teardown."""

    def make(builder: StandInGraph | None = None) -> RaySupervisor:
        config = SupervisorConfig(
            workers=2,
            tick_interval_s=TICK_S,
            shm_dir=tmp_path / 'shm',
            shm_min_age_s=0.0,
            seed=3,
            domain_id_base=DOMAIN_BASE,
            worker=replace(FAST, start_grace_period_s=20.0),
        )
        campaign = Campaign.open(tmp_path / 'campaign', argv=['test'])
        supervisor = RaySupervisor(
            campaign,
            config,
            find_terrains(terrain_dir),
            terrain_dir=terrain_dir,
            graph_builder=builder or StandInGraph(),
            dds_profile=DEFAULT_DDS_PROFILE,
            ray_config=RayBackendConfig(stage_root=tmp_path / 'nodes'),
        )

        def close() -> None:
            """A failed test still stops its actors and graphs."""
            if supervisor.started and not supervisor.finished:
                supervisor.stop('test teardown')
            campaign.close()

        request.addfinalizer(close)
        return supervisor

    return make


def _drive(supervisor: RaySupervisor, until: Callable[[], bool], what: str) -> None:
    """Tick until the condition holds."""
    deadline = time.monotonic() + WAIT_S
    while not until():
        assert time.monotonic() < deadline, f'not within {WAIT_S:g} s: {what}\n' + _story(
            supervisor
        )
        supervisor.tick()
        time.sleep(TICK_S)


def _story(supervisor: RaySupervisor) -> str:
    """Each slot's state and reason and the last events: what a failure report needs."""
    slots = [
        f'{w.worker_id} {w.state.name} on {w.node}: {w.last_reason}' for w in supervisor.workers
    ]
    events = [json.dumps(e, default=str)[:300] for e in list(supervisor.events.records)[-15:]]
    return '\n'.join(slots + events)


def _received(supervisor: RaySupervisor, worker_id: str) -> int:
    """Runs of that worker landed at the driver so far."""
    return sum(1 for e in supervisor.events.of_kind('run_received') if e['worker'] == worker_id)


def _no_graph_left(campaign_id: str) -> bool:
    """No process of any of the campaign's graphs is alive on this machine."""
    return not find_marked_processes(MARKER_ENV, f'{campaign_id}:')


def test_two_nodes_write_verified_runs_and_survive_killed_graphs_and_actors(
    open_ray_supervisor: Callable[..., RaySupervisor], tmp_path: Path
) -> None:
    """One actor per node; a killed node process restarts the graph, a killed actor the slot."""
    shm = tmp_path / 'shm'
    supervisor = open_ray_supervisor(StandInGraph({'simulator': ['--shm-segment-dir', str(shm)]}))
    supervisor.start()
    w0, w1 = supervisor.workers
    _drive(
        supervisor,
        lambda: (
            _received(supervisor, w0.worker_id) >= 1 and _received(supervisor, w1.worker_id) >= 1
        ),
        'runs from both slots',
    )
    assert w0.node != w1.node  # one CPU per node: Ray had to spread them
    # Graphs run at the niceness of a local graph, not at Ray's worker niceness of 15.
    assert {os.getpriority(os.PRIO_PROCESS, pid) for pid in w0.graph_pids.values()} == {0}

    killed = w0.graph_pids['simulator']
    os.kill(killed, signal.SIGKILL)
    _drive(
        supervisor,
        lambda: any(
            e['worker'] == w0.worker_id and e['cause'] == 'crash'
            for e in supervisor.events.of_kind('restart')
        ),
        'graph restart after its simulator was killed',
    )
    crash = next(e for e in supervisor.events.of_kind('crash') if e['worker'] == w0.worker_id)
    assert crash['node'] == w0.node and crash['exits'][0]['signal'] == 'SIGKILL'
    # The killed simulator's shared memory is cleaned on its node; live graphs keep theirs.
    _drive(
        supervisor,
        lambda: not (shm / f'fastrtps_standin_{killed}').exists(),
        "the killed simulator's shm segment removed",
    )
    assert (shm / f'fastrtps_standin_{w1.graph_pids["simulator"]}').exists()

    first_pid = w1.report.pid
    # A dead actor process (OOM killer, crash). Not ray.kill: its RPC to the raylet can fail
    # ('Socket closed'), after which the GCS waits for a restart while the old process runs.
    os.kill(first_pid, signal.SIGKILL)
    _drive(supervisor, lambda: supervisor.events.of_kind('actor_restarted'), 'actor restart')
    lost = supervisor.events.of_kind('actor_lost')[0]
    assert lost['worker'] == w1.worker_id and lost['node'] and lost['cause']
    before = _received(supervisor, w1.worker_id)
    _drive(
        supervisor,
        lambda: _received(supervisor, w1.worker_id) > before,
        'runs from the restarted actor',
    )
    assert w1.report.pid != first_pid and w1.instance >= 2  # graph numbers go on

    summary = supervisor.stop('test done')
    received = len(supervisor.events.of_kind('run_received'))
    recordings = summary['recordings']
    assert recordings['verified'] and recordings['partial_files'] == 0
    assert recordings['runs_complete'] == received  # every landed run, nothing else
    assert set(summary['per_node']) == {w0.node, w1.node}
    assert _no_graph_left(supervisor.campaign.campaign_id)
    staged = [
        p for p in (tmp_path / 'nodes').rglob('recordings/*') if not p.name.startswith('.')
    ]  # the killed actor's cut run stays partial
    assert staged == []  # every finished run reached the driver before the actors went


def test_an_actor_that_cannot_set_up_fails_its_slot_with_the_reason(
    open_ray_supervisor: Callable[..., RaySupervisor], tmp_path: Path
) -> None:
    """A node whose stage holds another file under a terrain's name: failed, never a hang."""
    supervisor = open_ray_supervisor()
    spec = supervisor.workers[0].spec
    stage = tmp_path / 'nodes' / 'terrains' / spec.terrain_set_sha256[:16]
    stage.mkdir(parents=True)
    squatter = stage / spec.terrains[0].png.name
    squatter.write_bytes(b'not the terrain')
    supervisor.start()
    _drive(
        supervisor,
        lambda: len(supervisor.events.of_kind('failed')) == len(supervisor.workers),
        'both slots failed',
    )
    reasons = {e['worker']: e['reason'] for e in supervisor.events.of_kind('failed')}
    assert set(reasons) == {w.worker_id for w in supervisor.workers}
    assert all('could not set up' in r and 'other content' in r for r in reasons.values())
    assert squatter.read_bytes() == b'not the terrain'  # never overwritten
    assert all(w.done for w in supervisor.workers)


def test_losing_a_node_keeps_the_runs_that_arrived_and_the_other_node_goes_on(
    open_ray_supervisor: Callable[..., RaySupervisor], cluster: tuple[Cluster, object]
) -> None:
    """The raylet of one node dies mid-campaign: its slot is lost, the other keeps landing."""
    ray_cluster, second = cluster
    supervisor = open_ray_supervisor()
    supervisor.start()
    _drive(
        supervisor,
        lambda: all(_received(supervisor, w.worker_id) >= 1 for w in supervisor.workers),
        'runs from both slots',
    )
    doomed_id = second.node_id[:8]
    doomed = next(w for w in supervisor.workers if w.node.endswith(doomed_id))
    survivor = next(w for w in supervisor.workers if w is not doomed)
    graph_pids = list(doomed.graph_pids.values())

    ray_cluster.remove_node(second, allow_graceful=False)
    _drive(supervisor, lambda: supervisor.events.of_kind('actor_lost'), 'the lost actor noticed')
    lost = supervisor.events.of_kind('actor_lost')[0]
    assert lost['worker'] == doomed.worker_id and lost['node'] == doomed.node
    arrived = _received(supervisor, doomed.worker_id)
    before = _received(supervisor, survivor.worker_id)
    _drive(
        supervisor,
        lambda: _received(supervisor, survivor.worker_id) >= before + 2,
        'runs from the surviving node',
    )
    _drive(
        supervisor,
        lambda: all(gone(pid) for pid in graph_pids),
        "the lost node's graph processes gone",
    )

    summary = supervisor.stop('test done')
    assert summary['recordings']['verified']
    assert summary['per_node'][doomed.node]['runs'] == arrived  # kept, none half-written
    assert summary['recordings']['runs_complete'] == len(supervisor.events.of_kind('run_received'))


CLI_SCRIPT = """
import os
import sys
from process_supervisor.cli import main
from foothold_testing.stand_in import StandInGraph
shm = ['--shm-segment-dir', os.environ['STAND_IN_SHM_DIR']]
sys.exit(main(sys.argv[1:], graph_builder=StandInGraph({'simulator': shm})))
"""


def test_ctrl_c_of_the_driver_stops_every_actor_and_leaves_no_graph(
    cluster: tuple[Cluster, object], tmp_path: Path, terrain_dir: Path
) -> None:
    """`foothold collect --backend ray` as a separate driver process, stopped by SIGINT."""
    ray_cluster, _ = cluster
    out = tmp_path / 'campaign'
    argv = [
        sys.executable,
        '-c',
        CLI_SCRIPT,
        'collect',
        '--backend',
        'ray',
        '--ray-address',
        ray_cluster.address,
        '--ray-stage-dir',
        str(tmp_path / 'nodes'),
        '--terrains',
        str(terrain_dir),
        '--out',
        str(out),
        '--workers',
        '1',
        '--domain-id-base',
        str(DOMAIN_BASE),
        '--shm-dir',
        str(tmp_path / 'shm'),
        '--seed',
        '5',
    ]
    shm = tmp_path / 'shm'
    driver = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        env={**os.environ, 'STAND_IN_SHM_DIR': str(shm)},
    )
    try:
        deadline = time.monotonic() + WAIT_S
        while not any(e['event'] == 'run_received' for e in read_events(out / EVENTS_FILE)):
            assert driver.poll() is None, driver.stdout.read().decode()
            assert time.monotonic() < deadline, 'no run landed'
            time.sleep(0.2)
        assert list(shm.glob('fastrtps_standin_*'))  # a live graph holds its segment
        driver.send_signal(signal.SIGINT)
        output = driver.communicate(timeout=WAIT_S)[0].decode()
    finally:
        if driver.poll() is None:
            driver.kill()
    assert driver.returncode == 0, output
    events = list(read_events(out / EVENTS_FILE))
    kinds = [e['event'] for e in events]
    assert kinds.index('actor_stopped') < kinds.index('session_end')
    actor_pids = [e['pid'] for e in events if e['event'] == 'actor_ready']
    campaign_id = json.loads((out / 'campaign.json').read_text())['campaign_id']
    deadline = time.monotonic() + WAIT_S
    while not (_no_graph_left(campaign_id) and all(gone(pid) for pid in actor_pids)):
        assert time.monotonic() < deadline, 'graph or actor processes left behind'
        time.sleep(0.2)
    assert list(shm.iterdir()) == []  # no shared-memory file left behind
    stop = next(e for e in events if e['event'] == 'stop')
    assert stop['signals'] == ['SIGINT']  # the nodes got the polite signal and took it
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['recordings']['verified'] and summary['recordings']['runs_complete'] >= 1
