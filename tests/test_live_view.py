"""The live view in a real graph: a WebSocket client gets the robot's transforms from it."""

from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

from rclpy.qos import DurabilityPolicy, QoSProfile
from ros_graph import GraphHarness
from std_msgs.msg import String
from synthetic_states import crawl_states

from foothold_msgs.msg import QuadrupedState
from foothold_recorder.viewer_cdr import deserialize
from foothold_sim.robot_description import robot_urdf
from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.graph_calls import spin_until
from foothold_testing.ws_client import FoxgloveClient
from process_supervisor.graph import DEFAULT_INSTALL_DIR, node_executable

VIEWER = node_executable(DEFAULT_INSTALL_DIR, 'foothold_recorder', 'viewer')
START_TIMEOUT_S = 60.0  # node start and DDS discovery on a loaded 2-core machine
MESSAGE_TIMEOUT_S = 20.0
PUBLISH_PERIOD_S = 0.01
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def free_port() -> int:
    """A TCP port nothing listens on now (the server binds it a moment later)."""
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


def _connect(port: int, deadline: float) -> FoxgloveClient:
    while True:
        try:
            return FoxgloveClient(port)
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def test_a_websocket_client_receives_the_robots_transforms(
    ros_graph: GraphHarness, ros_node, tmp_path: Path
):
    terrain_png = save_terrain(
        generate_terrain(TerrainConfig(size_px=257), seed=3), tmp_path / 'terrains'
    )
    port = free_port()
    viewer = ros_graph.start(
        'viewer',
        [VIEWER, '--ros-args', '-p', f'port:={port}', '-p', f'terrain_file:={terrain_png}'],
    )
    description = ros_node.create_publisher(String, 'robot_description', LATCHED)
    description.publish(String(data=robot_urdf()))
    states = ros_node.create_publisher(QuadrupedState, 'quadruped_state', 10)
    assert spin_until(ros_node, lambda: states.get_subscription_count() > 0, START_TIMEOUT_S), (
        ros_graph.log('viewer')
    )
    assert viewer.poll() is None, ros_graph.log('viewer')

    stream = crawl_states(n_cycles=40)  # 16 s of states at 100 Hz
    sent = {s.header.stamp.sec * 1_000_000_000 + s.header.stamp.nanosec: s for s in stream}
    stop = threading.Event()

    def publish() -> None:  # publishing needs no spinning: a thread keeps the states coming
        for state in stream:
            if stop.wait(PUBLISH_PERIOD_S):
                return
            states.publish(state)

    publisher = threading.Thread(target=publish, daemon=True)
    client = _connect(port, time.monotonic() + START_TIMEOUT_S)
    publisher.start()
    try:
        tf = client.wait_for_channel('/tf', START_TIMEOUT_S)  # advertised with the first state
        assert (tf['encoding'], tf['schemaName']) == ('cdr', 'tf2_msgs/msg/TFMessage')
        client.subscribe(tf, 1)
        log_ns, payload = client.message(1, MESSAGE_TIMEOUT_S)
        deadline = time.monotonic() + MESSAGE_TIMEOUT_S
        while log_ns not in sent and time.monotonic() < deadline:  # another graph's state
            log_ns, payload = client.message(1, MESSAGE_TIMEOUT_S)
    finally:
        stop.set()
        publisher.join()
        client.close()
    message = deserialize(payload, 'tf2_msgs/msg/TFMessage')
    first = message.transforms[0]
    assert (first.header.frame_id, first.child_frame_id) == ('world', 'base')
    children = {t.child_frame_id for t in message.transforms}
    assert {'LF_FOOT', 'RF_FOOT', 'LH_FOOT', 'RH_FOOT'} <= children  # the URDF's joint tree
    state = sent[log_ns]  # logged at the state's sim time
    got = first.transform.translation
    assert (got.x, got.y, got.z) == (
        state.body_pose.position.x,
        state.body_pose.position.y,
        state.body_pose.position.z,
    )
    assert '127.0.0.1' in ros_graph.log('viewer')
