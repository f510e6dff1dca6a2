"""The simulator NODE's real-time factor, CPU and memory, run the way a collection graph runs it.

Used by bench/sim_speed. The node runs as its own process with the project's environment
(loopback DDS profile, its own ROS_DOMAIN_ID). Two probes:

  graph  as `foothold collect` runs it: lockstep:=true, two quadruped_state readers matched
         (this process, taking raw bytes on the recorder's reliable KEEP_ALL QoS and decoding
         them with the struct codec as the robot supervisor does, and granting sim time in
         the supervisor's windows on sim_grant; and a real recorder node, idle between runs)
  rclpy  the simple probe: free-running, one reader that deserialises every state into a
         rclpy QuadrupedState object. Its reader is slower than the node, so on a 2-core
         machine the node waits on the reliable KEEP_ALL back-pressure: that probe measured
         the reader as much as the node.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import psutil

from foothold_sim.terrain import Terrain, save_terrain
from foothold_supervisor.clearance import GRANT_WINDOW_S, Clearance
from process_supervisor.domain_lease import lease_domains
from process_supervisor.graph import DEFAULT_INSTALL_DIR, node_executable
from process_supervisor.ros_environment import ros_environment

FIRST_DOMAIN_ID = 150  # leased machine-wide, so a running campaign or test is not disturbed
WARMUP_S = 5.0  # wall seconds after the first state before timing
COMMAND_PERIOD_S = 0.2  # cmd_vel repeat period of the free-running probe, wall
SPIN_TIMEOUT_S = 0.01
START_TIMEOUT_S = 60.0
PROBES = ('graph', 'rclpy')


def measure_node(
    terrain: Terrain, seconds: float, walk_speed_mps: float, probe: str = 'graph'
) -> dict:
    """Start the node on `terrain`, walk for `seconds` of wall time, return its figures."""
    if probe not in PROBES:
        raise ValueError(f'probe must be one of {PROBES}, got {probe!r}')
    lease = lease_domains(1, FIRST_DOMAIN_ID)[0]
    env = ros_environment(lease.domain_id)
    os.environ.update(env)
    import rclpy

    processes: list[subprocess.Popen] = []
    with tempfile.TemporaryDirectory() as tmp:
        png = save_terrain(terrain, Path(tmp)).with_suffix('.png')
        lockstep = 'true' if probe == 'graph' else 'false'
        node = _spawn(
            [
                str(node_executable(DEFAULT_INSTALL_DIR, 'foothold_sim', 'simulator')),
                '--ros-args',
                '-p',
                f'terrain_file:={png}',
                '-p',
                f'lockstep:={lockstep}',
            ],
            env,
        )
        processes.append(node)
        if probe == 'graph':
            recorder = node_executable(DEFAULT_INSTALL_DIR, 'foothold_recorder', 'recorder')
            processes.append(
                _spawn([str(recorder), '--ros-args', '-p', f'output_dir:={tmp}/rec'], env)
            )
        rclpy.init(domain_id=lease.domain_id)
        try:
            probe_type = _GraphProbe if probe == 'graph' else _RclpyProbe
            return _timed_walk(probe_type(walk_speed_mps), node.pid, seconds)
        finally:
            rclpy.try_shutdown()
            for process in processes:
                _stop(process)
            lease.release()


def _spawn(argv: list[str], env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen(
        argv,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


def _stop(process: subprocess.Popen) -> None:
    os.killpg(process.pid, 2)
    try:
        process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, 9)
        process.wait()


class _Probe:
    """A node taking quadruped_state; `stamps` holds the sim time of every state taken."""

    def __init__(self) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self.node = Node('sim_speed_probe')
        self.stamps: list[float] = []
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)

    def start_walking(self) -> None:
        """The robot was reset: walk from now on."""

    def walk(self) -> None:
        """Called every spin (commands)."""

    def spin(self) -> None:
        self.executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
        self.walk()


class _GraphProbe(_Probe):
    """Raw states decoded with the struct codec, lockstep grants as the robot supervisor's."""

    def __init__(self, walk_speed_mps: float) -> None:
        super().__init__()
        from foothold_msgs.msg import QuadrupedState, SimGrant
        from foothold_msgs_py.quadruped_state_cdr import decode_quadruped_state
        from foothold_recorder.topics import RECORDING_QOS
        from foothold_sim.simulator_node import GRANT_QOS

        self._decode = decode_quadruped_state
        self._speed = walk_speed_mps
        self._grant_type = SimGrant
        self.clearance = Clearance(GRANT_WINDOW_S)
        self._walking = False
        self._grants = self.node.create_publisher(SimGrant, 'sim_grant', GRANT_QOS)
        self.node.create_subscription(
            QuadrupedState, 'quadruped_state', self._on_state, RECORDING_QOS, raw=True
        )

    def start_walking(self) -> None:
        """The robot was reset at sim time 0: the run's first grant."""
        self._walking = True
        self._grant(self.clearance.begin_run())

    def _on_state(self, data: bytes) -> None:
        stamp_s = self._decode(data).stamp_s
        self.stamps.append(stamp_s)
        self.clearance.saw_state(stamp_s)
        if self._walking:
            self._grant(self.clearance.judged(stamp_s))

    def _grant(self, until_s: float | None) -> None:
        if until_s is not None:
            self._grants.publish(
                self._grant_type(
                    run_start_s=self.clearance.run_start_s,
                    until_s=until_s,
                    linear_x=self._speed,
                    angular_z=0.0,
                )
            )


class _RclpyProbe(_Probe):
    """The probe of before: rclpy deserialises every state; cmd_vel drives the robot."""

    def __init__(self, walk_speed_mps: float) -> None:
        super().__init__()
        from geometry_msgs.msg import Twist

        from foothold_msgs.msg import QuadrupedState
        from foothold_recorder.topics import RECORDING_QOS

        self._twist = Twist()
        self._cmd = self.node.create_publisher(Twist, 'cmd_vel', 10)
        self._next_command = 0.0
        self.node.create_subscription(
            QuadrupedState,
            'quadruped_state',
            lambda m: self.stamps.append(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec),
            RECORDING_QOS,
        )

        self._speed = walk_speed_mps

    def start_walking(self) -> None:
        self._twist.linear.x = self._speed

    def walk(self) -> None:
        now = time.monotonic()
        if now >= self._next_command:
            self._cmd.publish(self._twist)
            self._next_command = now + COMMAND_PERIOD_S


def _timed_walk(probe: _Probe, node_pid: int, seconds: float) -> dict:
    """Reset the robot, walk WARMUP_S, then time `seconds` of wall time."""
    from foothold_msgs.srv import ResetRobot

    reset = probe.node.create_client(ResetRobot, 'reset_robot')
    if not reset.wait_for_service(timeout_sec=START_TIMEOUT_S):
        raise RuntimeError(f'the simulator node did not come up within {START_TIMEOUT_S:g} s')
    future = reset.call_async(ResetRobot.Request(x=-1.0, y=0.0, yaw=0.0))
    probe.executor.spin_until_future_complete(future, timeout_sec=30.0)
    probe.start_walking()
    _spin_until(probe, lambda: bool(probe.stamps), START_TIMEOUT_S)
    _spin_for(probe, WARMUP_S)
    process = psutil.Process(node_pid)
    cpu0, n0, sim0, wall0 = _cpu_s(process), len(probe.stamps), probe.stamps[-1], time.monotonic()
    _spin_for(probe, seconds)
    wall = time.monotonic() - wall0
    sim = probe.stamps[-1] - sim0
    cpu = _cpu_s(process) - cpu0
    return {
        'rtf_wall': sim / wall,
        'rtf_cpu': sim / cpu if cpu else 0.0,
        'node_cpu_share': cpu / wall,
        'states_per_s': (len(probe.stamps) - n0) / wall,
        'sim_s': sim,
        'rss_mb': process.memory_info().rss / 1e6,
    }


def _cpu_s(process: psutil.Process) -> float:
    times = process.cpu_times()
    return times.user + times.system


def _spin_for(probe: _Probe, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        probe.spin()


def _spin_until(probe: _Probe, done: Callable[[], bool], timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while not done():
        if time.monotonic() > deadline:
            raise RuntimeError(f'no quadruped_state within {timeout_s:g} s')
        probe.spin()
