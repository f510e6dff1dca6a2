"""The simulator NODE's real-time factor and memory, publishing state to a KEEP_ALL reader.

Used by bench/sim_speed. The node runs as its own process with the project's environment
(loopback DDS profile, its own ROS_DOMAIN_ID); this process subscribes to quadruped_state as
the recorder does, makes the robot walk, and measures sim time against wall time.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import time
from pathlib import Path

import psutil

from foothold_sim.terrain import Terrain, save_terrain
from process_supervisor.domain_lease import lease_domains
from process_supervisor.graph import DEFAULT_INSTALL_DIR, node_executable
from process_supervisor.ros_environment import ros_environment

NODE = node_executable(DEFAULT_INSTALL_DIR, 'foothold_sim', 'simulator')
FIRST_DOMAIN_ID = 150  # leased machine-wide, so a running campaign or test is not disturbed
WARMUP_S = 5.0  # wall seconds after the first state before timing
COMMAND_PERIOD_S = 0.2  # cmd_vel repeat period, wall


def measure_node(terrain: Terrain, seconds: float, walk_speed_mps: float) -> dict:
    """Start the node on `terrain`, walk, return its real-time factor, CPU share and memory."""
    lease = lease_domains(1, FIRST_DOMAIN_ID)[0]
    domain_id = lease.domain_id
    os.environ.update(ros_environment(domain_id))
    import rclpy
    from geometry_msgs.msg import Twist
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from foothold_msgs.msg import QuadrupedState
    from foothold_msgs.srv import ResetRobot

    with tempfile.TemporaryDirectory() as tmp:
        png = save_terrain(terrain, Path(tmp)).with_suffix('.png')
        node_process = subprocess.Popen(
            [NODE, '--ros-args', '-p', f'terrain_file:={png}'],
            env=ros_environment(domain_id),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        rclpy.init(domain_id=domain_id)
        probe = rclpy.create_node('sim_speed_probe')
        stamps: list[float] = []
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
        probe.create_subscription(
            QuadrupedState,
            'quadruped_state',
            lambda m: stamps.append(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec),
            qos,
        )
        cmd = probe.create_publisher(Twist, 'cmd_vel', 10)
        executor = rclpy.executors.SingleThreadedExecutor()
        executor.add_node(probe)
        try:
            reset = probe.create_client(ResetRobot, 'reset_robot')
            if not reset.wait_for_service(timeout_sec=60.0):
                raise RuntimeError('the simulator node did not come up within 60 s')
            future = reset.call_async(ResetRobot.Request(x=-1.0, y=0.0, yaw=0.0))
            executor.spin_until_future_complete(future, timeout_sec=30.0)
            walk = Twist()
            walk.linear.x = walk_speed_mps
            _spin_for(executor, cmd, walk, WARMUP_S)
            process = psutil.Process(node_process.pid)
            cpu0, n0, sim0, wall0 = (
                sum(process.cpu_times()[:2]),
                len(stamps),
                stamps[-1],
                time.monotonic(),
            )
            _spin_for(executor, cmd, walk, seconds)
            wall = time.monotonic() - wall0
            sim = stamps[-1] - sim0
            cpu = sum(process.cpu_times()[:2]) - cpu0
            rss_mb = process.memory_info().rss / 1e6
            return {
                'rtf_wall': sim / wall,
                'rtf_cpu': sim / cpu if cpu else 0.0,
                'node_cpu_share': cpu / wall,
                'states_per_s': (len(stamps) - n0) / wall,
                'rss_mb': rss_mb,
            }
        finally:
            probe.destroy_node()
            rclpy.try_shutdown()
            os.killpg(node_process.pid, 2)
            try:
                node_process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(node_process.pid, 9)
                node_process.wait()
            lease.release()


def _spin_for(executor, publisher, twist, seconds: float) -> None:
    """Take states as fast as they come; repeat the walk command every COMMAND_PERIOD_S."""
    deadline = next_command = time.monotonic()
    deadline += seconds
    while (now := time.monotonic()) < deadline:
        if now >= next_command:
            publisher.publish(twist)
            next_command = now + COMMAND_PERIOD_S
        executor.spin_once(timeout_sec=0.01)
