"""The graph harness: two separate processes exchange a QuadrupedState and a service call."""

from __future__ import annotations

from pathlib import Path

from ros_graph import GraphHarness

from foothold_msgs.msg import QuadrupedState
from foothold_msgs.srv import StartRecording
from foothold_testing.graph_calls import DISCOVERY_TIMEOUT_S, spin_until

STANDIN = Path(__file__).parent / 'standins' / 'state_and_recording_standin.py'


def test_state_topic_and_start_recording_between_processes(ros_graph: GraphHarness, ros_node):
    ros_graph.start_python('standin', STANDIN)
    received: list[QuadrupedState] = []
    ros_node.create_subscription(QuadrupedState, 'quadruped_state', received.append, 10)

    assert spin_until(ros_node, lambda: received, DISCOVERY_TIMEOUT_S), ros_graph.log('standin')
    state = received[0]
    assert state.header.frame_id == 'world'
    assert state.body_pose.position.x == 1.5
    assert [foot.foot_id for foot in state.feet] == ['LF', 'RF', 'LH', 'RH']
    assert [foot.in_contact for foot in state.feet] == [True, False, True, True]
    assert state.joint_names[0] == 'LF_HAA' and len(state.joint_positions) == 12

    client = ros_node.create_client(StartRecording, 'start_recording')
    assert client.wait_for_service(timeout_sec=DISCOVERY_TIMEOUT_S)
    future = client.call_async(StartRecording.Request(terrain_id='terrain_007'))
    assert spin_until(ros_node, future.done, DISCOVERY_TIMEOUT_S)
    response = future.result()
    assert response.success
    assert response.recording_id == 'terrain_007_0001'


def test_graph_processes_are_gone_after_stop(tmp_path: Path):
    graph = GraphHarness(tmp_path)
    process = graph.start_python('standin', STANDIN)
    graph.stop()
    assert process.poll() is not None
