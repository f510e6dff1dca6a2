"""The simulator node as a process: its state stream, /clock, cmd_vel and reset_robot."""

from __future__ import annotations

from pathlib import Path

import pytest
from collection_graph import executable
from ros_graph import GraphHarness

from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain
from foothold_testing.graph_calls import DISCOVERY_TIMEOUT_S, call, spin_until

TERRAIN_SIZE_PX = 513  # 5.12 m: the rim of a full-size terrain is outside it
PLACED_TOLERANCE_M = 0.05


@pytest.fixture
def simulator(ros_graph: GraphHarness, ros_node, tmp_path: Path):
    """A running simulator node and the test's subscriptions to what it publishes."""
    from geometry_msgs.msg import Twist
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from foothold_msgs.msg import QuadrupedState

    terrain = save_terrain(
        generate_terrain(TerrainConfig(size_px=TERRAIN_SIZE_PX), seed=3), tmp_path / 'terrains'
    )
    ros_graph.start(
        'simulator',
        [executable('foothold_sim', 'simulator'), '--ros-args', '-p', f'terrain_file:={terrain}'],
    )
    received = {'states': [], 'clock': []}
    keep_all = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    ros_node.create_subscription(
        QuadrupedState, 'quadruped_state', received['states'].append, keep_all
    )
    ros_node.create_subscription(Clock, '/clock', received['clock'].append, keep_all)
    cmd_vel = ros_node.create_publisher(Twist, 'cmd_vel', 10)
    assert spin_until(ros_node, lambda: len(received['states']) > 200, DISCOVERY_TIMEOUT_S), (
        ros_graph.log('simulator')
    )
    return received, cmd_vel


def stamp_s(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def test_states_come_at_100_hz_of_sim_time_and_clock_at_20_hz(simulator, ros_node):
    received, _ = simulator
    states = received['states'][:200]
    sequences = [s.sequence for s in states]
    assert sequences == list(range(sequences[0], sequences[0] + 200))  # none lost
    stamps = [stamp_s(s.header.stamp) for s in states]
    assert all(b - a == pytest.approx(0.01) for a, b in zip(stamps, stamps[1:]))
    clock = [stamp_s(c.clock) for c in received['clock']]
    assert len(clock) >= 30
    assert all(b - a == pytest.approx(0.05) for a, b in zip(clock, clock[1:]))
    # Every clock tick is the stamp of a state. The two subscriptions may match at slightly
    # different times and clock can arrive ahead of the (larger) states: compare the overlap.
    state_stamps = {(s.header.stamp.sec, s.header.stamp.nanosec) for s in received['states']}
    ticks = [(c.clock.sec, c.clock.nanosec) for c in received['clock']]
    compared = [t for t in ticks if min(state_stamps) <= t <= max(state_stamps)]
    assert len(compared) >= 30 and set(compared) <= state_stamps
    state = states[-1]
    assert state.header.frame_id == 'world' and state.status == state.STATUS_OK
    assert [f.foot_id for f in state.feet] == ['LF', 'RF', 'LH', 'RH']
    assert all(f.in_contact and f.contact_force.z > 20.0 for f in state.feet)  # standing
    assert len(state.joint_positions) == len(state.joint_names) == 12


def test_cmd_vel_walks_and_reset_robot_places_or_refuses(simulator, ros_node):
    from geometry_msgs.msg import Twist

    from foothold_msgs.srv import ResetRobot

    received, cmd_vel = simulator
    refused = call(ros_node, ResetRobot, 'reset_robot', ResetRobot.Request(x=40.0, y=0.0))
    assert not refused.success and 'cannot place the robot' in refused.message
    placed = call(ros_node, ResetRobot, 'reset_robot', ResetRobot.Request(x=-1.0, y=0.5, yaw=0.0))
    assert placed.success, placed.message
    # States published before the reset may still be queued for this reader (the simulator
    # runs many times faster than real time): wait for the placed pose, not for a count.

    def placed_there() -> bool:
        pose = received['states'][-1].body_pose.position
        return abs(pose.x + 1.0) < PLACED_TOLERANCE_M and abs(pose.y - 0.5) < PLACED_TOLERANCE_M

    assert spin_until(ros_node, placed_there, 10.0), received['states'][-1].body_pose.position
    start = received['states'][-1].body_pose.position
    walk = Twist()
    walk.linear.x = 0.05

    def walked() -> bool:
        cmd_vel.publish(walk)
        return received['states'][-1].body_pose.position.x > start.x + 0.1

    assert spin_until(ros_node, walked, 60.0)
    now = received['states'][-1].body_pose.position
    assert abs(now.y - start.y) < 0.05  # straight along +x (yaw 0)
