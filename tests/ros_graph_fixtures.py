"""Pytest fixtures for real ROS graphs on the loopback DDS profile (loaded via pytest.ini)."""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator
from pathlib import Path

import pytest
from ros_graph import GraphHarness

from process_supervisor.ros_environment import ros_environment

# The test process itself joins graphs as a participant: it needs the same DDS profile.
os.environ.update(ros_environment())
# Tests act as a user at a terminal: Ctrl-C reaches every command they start. A suite run
# from a script in the background (`make test &`, nohup) inherits SIGINT and SIGQUIT ignored,
# every child would keep them ignored through exec, and the Ctrl-C and stop tests would
# measure the launcher instead of the product.
signal.signal(signal.SIGINT, signal.default_int_handler)
signal.signal(signal.SIGQUIT, signal.SIG_DFL)


@pytest.fixture
def ros_graph(tmp_path: Path) -> Iterator[GraphHarness]:
    """A graph on its own leased ROS domain, torn down even when the test fails."""
    graph = GraphHarness(tmp_path)
    try:
        yield graph
    finally:
        graph.stop()


@pytest.fixture
def ros_node(ros_graph: GraphHarness):
    """An rclpy node of the test process, on the graph's domain."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=ros_graph.domain_id)
    node = rclpy.create_node('foothold_test_probe', context=context)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


# A test starts ROS graphs if it uses these fixtures or its module holds one of these names;
# such tests get the `graph` marker, so `make test-fast` (-m "not graph") leaves them out.
GRAPH_FIXTURES = frozenset({'ros_graph', 'ros_node'})
GRAPH_MODULE_NAMES = frozenset({'GraphHarness', 'RosGraph', 'start_collection_graph', 'rclpy'})


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark every test that starts a ROS graph with `graph`."""
    for item in items:
        module = getattr(item, 'module', None)
        names = set(vars(module)) if module is not None else set()
        if GRAPH_FIXTURES & set(getattr(item, 'fixturenames', ())) or GRAPH_MODULE_NAMES & names:
            item.add_marker(pytest.mark.graph)
