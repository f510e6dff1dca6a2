"""Talk to a test ROS graph from the test's own node: spin until, call a service, start nodes."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import rclpy

from process_supervisor.graph import DEFAULT_INSTALL_DIR, node_executable

# Generous: discovery between processes on a loaded 2-core machine can take seconds.
DISCOVERY_TIMEOUT_S = 20.0
SPIN_STEP_S = 0.05
RECORDER = node_executable(DEFAULT_INSTALL_DIR, 'foothold_recorder', 'recorder')
BAG_PLAYER = node_executable(DEFAULT_INSTALL_DIR, 'foothold_recorder', 'bag_player')


def spin_until(node, predicate: Callable[[], object], timeout_s: float) -> bool:
    """Spin the node's context until `predicate()` holds or the timeout passes."""
    executor = rclpy.executors.SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    clock = node.get_clock()
    deadline = clock.now().nanoseconds + int(timeout_s * 1e9)
    while not predicate() and clock.now().nanoseconds < deadline:
        executor.spin_once(timeout_sec=SPIN_STEP_S)
    executor.remove_node(node)
    return bool(predicate())


def call(node, srv_type, name: str, request):
    """Call service `name` from `node` and return its response (assert it answers)."""
    client = node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=DISCOVERY_TIMEOUT_S), f'no service {name}'
    future = client.call_async(request)
    assert spin_until(node, future.done, DISCOVERY_TIMEOUT_S), f'{name} did not answer'
    return future.result()


def start_recorder(graph, out: Path, terrain_dir: Path | None = None, name: str = 'recorder'):
    """Start a recorder node in `graph` (a ros_graph.GraphHarness) writing to `out`."""
    args = ['--ros-args', '-p', f'output_dir:={out}']
    if terrain_dir is not None:
        args += ['-p', f'terrain_dir:={terrain_dir}']
    graph.start(name, [RECORDER, *args])
