"""Stand-in simulator + recorder for the supervisor's graph test (not the real nodes).

As node `simulator` it publishes /clock and quadruped_state (sim time runs SIM_SPEEDUP times
faster than wall time), moves the body along its heading at the commanded cmd_vel speed,
rolls it over `--tilt-after-s` sim seconds after each reset, and serves reset_robot,
start_recording and stop_recording (the first reset, start or stop can be made to fail or to
hang). Every request it gets is appended to `--events` as one JSON line, for the test.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import rclpy
from geometry_msgs.msg import Twist
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from foothold_msgs.msg import QuadrupedState
from foothold_msgs.srv import ResetRobot, StartRecording, StopRecording

FOOT_IDS = ('LF', 'RF', 'LH', 'RH')
TICK_S = 0.005  # wall period of the stand-in's loop
SIM_SPEEDUP = 4.0  # sim seconds per wall second
TILT_ROLL_RAD = math.radians(60.0)
STAND_HEIGHT_M = 0.45
FOOTHOLDS_PER_RUN = 7


class StandinSimRecorder(Node):
    """A kinematic 'robot' and a recorder that only logs what it is asked."""

    def __init__(
        self,
        events: Path,
        tilt_after_s: float,
        fail_first_reset: bool,
        fail_first_start: bool,
        slow_first_stop_s: float,
    ) -> None:
        """Publishers, services and the loop timer (wall clock)."""
        super().__init__('simulator')
        self.declare_parameter('real_time_factor', 1.0)
        self.add_on_set_parameters_callback(self._on_parameters)
        self._events = events
        self._tilt_after_s = tilt_after_s
        self._fail_reset = fail_first_reset
        self._fail_start = fail_first_start
        self._slow_stop_s = slow_first_stop_s
        self._sim_ns = 0
        self._pose = (0.0, 0.0, 0.0)  # x_m, y_m, yaw_rad
        self._reset_at_ns = 0
        self._speed_mps = 0.0
        self._sequence = 0
        self._recordings = 0
        self._clock_pub = self.create_publisher(Clock, '/clock', 10)
        self._state_pub = self.create_publisher(QuadrupedState, 'quadruped_state', 10)
        self.create_subscription(Twist, 'cmd_vel', self._on_cmd_vel, 10)
        # Services in their own threads: a hanging stop must not stop the clock.
        services = ReentrantCallbackGroup()
        self.create_service(ResetRobot, 'reset_robot', self._on_reset, callback_group=services)
        self.create_service(
            StartRecording, 'start_recording', self._on_start, callback_group=services
        )
        self.create_service(
            StopRecording, 'stop_recording', self._on_stop, callback_group=services
        )
        self.create_timer(TICK_S, self._tick)

    def _log(self, **event) -> None:
        """Append one event, stamped with sim time."""
        event['sim_time_s'] = self._sim_ns * 1e-9
        with self._events.open('a') as stream:
            stream.write(json.dumps(event) + '\n')

    def _on_parameters(self, parameters) -> SetParametersResult:
        """Accept and log real_time_factor."""
        for parameter in parameters:
            self._log(event='set_parameter', name=parameter.name, value=parameter.value)
        return SetParametersResult(successful=True)

    def _on_cmd_vel(self, msg: Twist) -> None:
        """Log speed changes."""
        if msg.linear.x != self._speed_mps:
            self._log(event='cmd_vel', linear_x=msg.linear.x, angular_z=msg.angular.z)
        self._speed_mps = msg.linear.x

    def _on_reset(self, request, response):
        """Place the robot (the first reset fails when asked to)."""
        response.success = not self._fail_reset
        self._fail_reset = False
        if response.success:
            self._pose = (request.x, request.y, request.yaw)
            self._reset_at_ns = self._sim_ns
        response.message = 'placed' if response.success else 'stand-in refuses the first reset'
        self._log(
            event='reset', x=request.x, y=request.y, yaw=request.yaw, success=response.success
        )
        return response

    def _on_start(self, request, response):
        """Start a 'recording' (the first start fails when asked to)."""
        response.success = not self._fail_start
        self._fail_start = False
        if response.success:
            self._recordings += 1
            response.recording_id = f'{request.terrain_id}_{self._recordings:04d}'
        response.message = 'started' if response.success else 'stand-in refuses the first start'
        self._log(
            event='start',
            terrain_id=request.terrain_id,
            run_label=request.run_label,
            success=response.success,
            recording_id=response.recording_id,
        )
        return response

    def _on_stop(self, request, response):
        """Stop the 'recording' (the first stop hangs for a while when asked to)."""
        self._log(event='stop', reason=request.reason)
        slow_s, self._slow_stop_s = self._slow_stop_s, 0.0
        if slow_s > 0.0:
            time.sleep(slow_s)  # a hung recorder, in a service thread of its own
            self._log(event='late_stop_answer', reason=request.reason)
        response.success = True
        response.footholds_recorded = FOOTHOLDS_PER_RUN
        response.paths_written = [f'/nowhere/run_{self._recordings:04d}.json']
        return response

    def _tick(self) -> None:
        """Advance sim time, move the body, publish /clock and the state."""
        dt_s = TICK_S * SIM_SPEEDUP
        self._sim_ns += int(dt_s * 1e9)
        x, y, yaw = self._pose
        x += self._speed_mps * dt_s * math.cos(yaw)
        y += self._speed_mps * dt_s * math.sin(yaw)
        self._pose = (x, y, yaw)
        tilted = (self._sim_ns - self._reset_at_ns) * 1e-9 > self._tilt_after_s
        roll = TILT_ROLL_RAD if tilted else 0.0

        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = divmod(self._sim_ns, 10**9)
        self._clock_pub.publish(clock)
        msg = QuadrupedState()
        msg.header.stamp = clock.clock
        msg.header.frame_id = 'world'
        self._sequence += 1
        msg.sequence = self._sequence
        msg.status = QuadrupedState.STATUS_OK
        msg.body_pose.position.x, msg.body_pose.position.y = x, y
        msg.body_pose.position.z = STAND_HEIGHT_M
        # q = yaw about z, then roll about the body x axis.
        cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
        cr, sr = math.cos(roll / 2), math.sin(roll / 2)
        q = msg.body_pose.orientation
        q.w, q.x, q.y, q.z = cy * cr, cy * sr, sy * sr, sy * cr
        for foot, foot_id in zip(msg.feet, FOOT_IDS):
            foot.foot_id = foot_id
            foot.in_contact = True
        self._state_pub.publish(msg)


def main() -> None:
    """Parse the options and spin until SIGINT."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--events', type=Path, required=True)
    parser.add_argument('--tilt-after-s', type=float, default=3.0)
    parser.add_argument('--fail-first-reset', action='store_true')
    parser.add_argument('--fail-first-start', action='store_true')
    parser.add_argument('--slow-first-stop-s', type=float, default=0.0)
    options = parser.parse_args()
    rclpy.init()
    node = StandinSimRecorder(
        options.events,
        options.tilt_after_s,
        options.fail_first_reset,
        options.fail_first_start,
        options.slow_first_stop_s,
    )
    try:
        rclpy.spin(node, MultiThreadedExecutor(num_threads=3))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
