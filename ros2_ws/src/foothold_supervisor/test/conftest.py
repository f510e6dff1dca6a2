"""Fixtures of the supervisor tests: a real ROS graph on the loopback DDS profile."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest
from ros_graph import RosGraph

from process_supervisor.ros_environment import ros_environment

# Any rclpy context of the test process itself must use the same DDS profile.
os.environ.update(ros_environment())


@pytest.fixture
def ros_graph(tmp_path: Path) -> Iterator[RosGraph]:
    """A graph on its own ROS domain, torn down even when the test fails."""
    graph = RosGraph(tmp_path)
    try:
        yield graph
    finally:
        graph.stop()
