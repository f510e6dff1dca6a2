"""Fuzzing a running collection graph: no input kills a node or a recording.

The real simulator, robot supervisor and recorder run on a small terrain while the test sends
a few hundred seeded random and hostile cmd_vel messages, reset_robot, start_recording and
stop_recording requests in any order, and parameter requests. Afterwards every node is alive,
answers a good request, and the recording in progress closes and verifies.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from collection_graph import start_collection_graph
from fuzz_inputs import GOOD_TERRAIN_ID, HostileInputs
from geometry_msgs.msg import Twist
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter
from ros_graph import GraphHarness

from foothold_msgs.srv import ResetRobot, StartRecording, StopRecording
from foothold_msgs_py.run_files import find_recordings
from foothold_recorder.recording import read_recording
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.graph_calls import DISCOVERY_TIMEOUT_S, spin_until
from process_supervisor.verify import verify_recordings

TERRAIN_SIZE_PX = 513  # 5.12 m; the rim is scaled down with it (as test_collection_graph)
SUPERVISOR = {'rim_diameter_m': 3.0}
SEED = 14
ROUNDS = 200  # one input per round (cmd_vel: a burst of 5); its kind drawn at random
ANSWER_TIMEOUT_S = 10.0
CMD_VEL_BURST = 5  # topic messages cost nothing to send: a few per round
# Robot supervisor startup + the simulator's first states, then time to run.
GRAPH_READY_TIMEOUT_S = 30.0
STATE_AFTER_FUZZ_TIMEOUT_S = 10.0
# service_timeout_s of the supervisor applies at run time: a tiny one would only fail runs.
PARAMETER_NAMES = {
    'sim_set': ('real_time_factor', 'real_time_factor', 'seed', 'terrain_file', 'no_such'),
    'rec_set': ('output_dir', 'terrain_dir', 'real_time_factor', 'no_such'),
    'sup_set': ('rim_diameter_m', 'runs', 'seed', 'walk_speed_mps', 'no_such'),
}
KINDS = ('cmd_vel', 'reset_robot', 'start_recording', 'stop_recording', 'set_parameters')


class Prober:
    """Clients of the graph's services from the test process, each call answered or failed."""

    def __init__(self, node) -> None:
        self.node = node
        self.clients = {
            'reset_robot': node.create_client(ResetRobot, 'reset_robot'),
            'start_recording': node.create_client(StartRecording, 'start_recording'),
            'stop_recording': node.create_client(StopRecording, 'stop_recording'),
            'sim_set': node.create_client(SetParameters, '/simulator/set_parameters'),
            'sim_get': node.create_client(GetParameters, '/simulator/get_parameters'),
            'rec_set': node.create_client(SetParameters, '/recorder/set_parameters'),
            'sup_get': node.create_client(GetParameters, '/robot_supervisor/get_parameters'),
            'sup_set': node.create_client(SetParameters, '/robot_supervisor/set_parameters'),
        }
        for name, client in self.clients.items():
            assert client.wait_for_service(timeout_sec=DISCOVERY_TIMEOUT_S), f'no {name}'
        self.cmd_vel = node.create_publisher(Twist, 'cmd_vel', 10)

    def call(self, name: str, request):
        """The answer of one request; fails the test if it is not answered in time."""
        future = self.clients[name].call_async(request)
        assert spin_until(self.node, future.done, ANSWER_TIMEOUT_S), f'{name} did not answer'
        return future.result()


def _fuzz_once(prober: Prober, inputs: HostileInputs, kind: str) -> str:
    """Send one input of `kind`; a service must answer (success or a reason). Returns the
    kind as counted (parameter requests by node)."""
    if kind == 'cmd_vel':
        for _ in range(CMD_VEL_BURST):
            twist = Twist()
            twist.linear.x, twist.linear.y = inputs.number(1.0), inputs.number(1.0)
            twist.angular.z = inputs.number(1.0)
            prober.cmd_vel.publish(twist)
    elif kind == 'reset_robot':
        answer = prober.call(
            'reset_robot',
            ResetRobot.Request(
                x=inputs.number(2.0), y=inputs.number(2.0), yaw=inputs.number(math.pi)
            ),
        )
        assert answer.success or answer.message
    elif kind == 'start_recording':
        answer = prober.call(
            'start_recording',
            StartRecording.Request(terrain_id=inputs.text(), run_label=inputs.text()),
        )
        assert answer.success or answer.message
    elif kind == 'stop_recording':
        answer = prober.call('stop_recording', StopRecording.Request(reason=inputs.text()))
        assert answer.success or answer.message
    else:
        target = inputs.choice(('sim_set', 'rec_set', 'sup_set'))
        name = inputs.choice(PARAMETER_NAMES[target])
        parameter = Parameter(name, value=inputs.parameter_value()).to_parameter_msg()
        answer = prober.call(target, SetParameters.Request(parameters=[parameter]))
        assert len(answer.results) == 1
        return f'{kind} {target.split("_")[0]}'
    return kind


@pytest.fixture
def fuzz_graph(ros_graph: GraphHarness, tmp_path: Path):
    """The real graph on a small terrain named like the good terrain id."""
    terrain = generate_terrain(
        TerrainConfig(size_px=TERRAIN_SIZE_PX), seed=3, terrain_id=GOOD_TERRAIN_ID
    )
    terrain_png = save_terrain(terrain, tmp_path / 'terrains').with_suffix('.png')
    out = tmp_path / 'worker' / 'recordings'
    start_collection_graph(ros_graph, terrain_png, out, seed=2, supervisor_params=SUPERVISOR)
    deadline = time.monotonic() + GRAPH_READY_TIMEOUT_S
    while time.monotonic() < deadline and not (out.parent / 'status.json').is_file():
        time.sleep(0.2)
    return ros_graph, out


def test_hostile_inputs_leave_every_node_alive_and_the_recording_whole(
    fuzz_graph, ros_node, capsys
):
    graph, out = fuzz_graph
    prober = Prober(ros_node)
    inputs = HostileInputs(SEED)
    sent: Counter[str] = Counter()
    started = time.monotonic()
    # Start a run of our own first, so that NaN commands arrive while recording.
    prober.call('stop_recording', StopRecording.Request(reason='fuzz_setup'))
    prober.call('start_recording', StartRecording.Request(terrain_id=GOOD_TERRAIN_ID))
    for _ in range(ROUNDS):
        kind = inputs.choice(KINDS)
        sent[_fuzz_once(prober, inputs, kind)] += CMD_VEL_BURST if kind == 'cmd_vel' else 1
        dead = {n: p.returncode for n, p in graph.processes.items() if p.poll() is not None}
        assert not dead, (
            f'died after {sum(sent.values())} inputs {dict(sent)}: {dead}\n'
            + '\n'.join(graph.log(n)[-2000:] for n in dead)
        )
    fuzz_s = time.monotonic() - started
    with capsys.disabled():
        print(f'\nfuzz: sent {dict(sent)} ({sum(sent.values())} inputs) in {fuzz_s:.1f} s')

    # Every node still answers a good request.
    good_rtf = Parameter('real_time_factor', value=0.0).to_parameter_msg()
    assert (
        prober.call('sim_set', SetParameters.Request(parameters=[good_rtf])).results[0].successful
    )
    rtf = prober.call('sim_get', GetParameters.Request(names=['real_time_factor']))
    assert rtf.values[0].double_value == 0.0
    moved = Parameter('output_dir', value='/tmp/elsewhere').to_parameter_msg()
    refused = prober.call('rec_set', SetParameters.Request(parameters=[moved])).results[0]
    assert not refused.successful and 'read at start only' in refused.reason
    kept = Parameter('rim_diameter_m', value=2.0).to_parameter_msg()
    refused = prober.call('sup_set', SetParameters.Request(parameters=[kept])).results[0]
    assert not refused.successful and 'read-only' in refused.reason  # rclpy's read_only
    reset = prober.call('reset_robot', ResetRobot.Request(x=0.0, y=0.0, yaw=0.5))
    assert reset.success, reset.message
    assert (
        prober.call('sup_get', GetParameters.Request(names=['seed'])).values[0].integer_value == 2
    )
    # Close whatever run is open (ours or the supervisor's): it must stop and verify.
    start = prober.call('start_recording', StartRecording.Request(terrain_id=GOOD_TERRAIN_ID))
    assert start.success or 'already recording' in start.message, start.message
    states = []
    ros_node.create_subscription(Twist, 'cmd_vel', states.append, 10)
    assert spin_until(ros_node, lambda: states, STATE_AFTER_FUZZ_TIMEOUT_S), (
        'the robot supervisor publishes no cmd_vel any more'
    )
    stop = prober.call('stop_recording', StopRecording.Request(reason='fuzz_done'))
    assert stop.success or 'not recording' in stop.message, stop.message
    dead = {n: p.returncode for n, p in graph.processes.items() if p.poll() is not None}
    assert not dead, dead

    report = verify_recordings(out)
    assert report.verified and not report.unpaired, report.to_json()
    assert report.runs_complete >= 1
    recordings = [read_recording(p) for p in find_recordings(out)]
    drops = Counter()
    for recording in recordings:
        drops.update(recording.meta.message_drops)
        track = recording.global_track  # only finite commands reach the recording
        assert (
            np.isfinite(track.desired_speed).all() and np.isfinite(track.desired_direction).all()
        )
    assert drops['cmd_vel_not_finite'] > 0, drops  # NaN commands are counted, not kept
    assert 'rejected cmd_vel_not_finite' in graph.log('simulator')
    assert graph.log('simulator').count('rejected cmd_vel_not_finite') == 1  # logged once
