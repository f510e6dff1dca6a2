"""Robot supervisor node (thesis 3.1.4): places the robot, walks it, ends runs on deviations.

A thin adapter: the run state machine (run_state), the deviation monitor (deviation), the
placements (placement) and the status file (status_file) are plain Python. Every service call
is asynchronous; callbacks never block. See docs/robot_supervisor.md.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import rclpy
from geometry_msgs.msg import Twist
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    ParameterValue,
)
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.srv import SetParameters
from rclpy.client import Client
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future

from foothold_msgs.msg import QuadrupedState, SimGrant
from foothold_msgs.srv import ResetRobot, StartRecording, StopRecording
from foothold_msgs_py.event_spin import spin_events
from foothold_msgs_py.quadruped_state_cdr import StateDecodeError
from foothold_supervisor.clearance import GRANT_WINDOW_S, Clearance
from foothold_supervisor.deviation import DeviationMonitor, DeviationThresholds
from foothold_supervisor.errors import StatusFileError, SupervisorError
from foothold_supervisor.placement import RIM_DIAMETER_M, Placement
from foothold_supervisor.run_list import RunList, parse_run_indices
from foothold_supervisor.run_state import (
    MAX_START_ATTEMPTS,
    MAX_STOP_ATTEMPTS,
    RunState,
    RunStateMachine,
)
from foothold_supervisor.state_reader import read_judged_state
from foothold_supervisor.status_file import SupervisorStatus, write_status_file
from foothold_supervisor.terrain_info import check_rim_fits, read_terrain_info
from foothold_supervisor.touchdowns import TouchdownCounter

NODE_NAME = 'robot_supervisor'
WALK_SPEED_MPS = 0.15  # ours: a slow static crawl; the thesis gives no speed
CMD_VEL_RATE_HZ = 5.0  # sim time; the command is repeated so a restarted simulator gets it
STATUS_PERIOD_S = 0.5  # wall time; the contract asks for at least one write per second
TICK_PERIOD_S = 0.1  # wall time; retries, service availability and call time-outs
SERVICE_TIMEOUT_S = 10.0  # wall time a service call may take before it counts as failed
LOG_THROTTLE_S = 5.0  # wall time between two 'waiting for service' messages
SPIN_SLICE_S = 0.5  # wall time; longest single wait of the executor loop
STATUS_OK = QuadrupedState.STATUS_OK

# Every state is judged (a skipped one could hide the deviation, and then the run's end would
# depend on CPU timing): reliable, and deeper than a lockstep simulator can run ahead (one
# grant window, 100 states by default). A free-running simulator may still outrun it.
STATE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE
)
GRANT_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
CMD_VEL_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE
)

# name -> (description with unit, (min, max)) of every DeviationThresholds parameter.
THRESHOLD_PARAMETERS: dict[str, tuple[str, tuple[float, float]]] = {
    'max_roll_pitch_deg': (
        ('end the run when |roll| or |pitch| exceeds this, deg (thesis 3.1.4: 40)'),
        (1.0, 180.0),
    ),
    'max_feet_in_air': (
        ('end the run when more feet than this are in the air, count (thesis 3.1.4: 2)'),
        (0, 3),
    ),
    'feet_in_air_debounce_s': (
        'the feet condition must last longer than this, s sim time',
        (0.0, 10.0),
    ),
    'edge_margin_m': (
        ('end the run within this distance of the terrain edge, m (thesis 3.1.4: 0.2)'),
        (0.0, 5.0),
    ),
    'no_movement_timeout_s': (
        ('end the run when the body stays put longer than this, s sim time (thesis 3.1.4: 15)'),
        (0.1, 600.0),
    ),
    'no_movement_distance_m': (
        ('the body counts as moving once it leaves a disc of this radius, m'),
        (0.0, 1.0),
    ),
    'settle_time_s': (
        ('after the start of a run only sim health is checked for this long, s sim time'),
        (0.0, 60.0),
    ),
}


def _descriptor(
    description: str, value_range: tuple[float, float] | None = None, integer: bool = False
) -> ParameterDescriptor:
    """A read-only ParameterDescriptor (parameters are read once at start-up)."""
    descriptor = ParameterDescriptor(description=description, read_only=True)
    if value_range is not None and integer:
        descriptor.integer_range = [
            IntegerRange(from_value=int(value_range[0]), to_value=int(value_range[1]), step=1)
        ]
    elif value_range is not None:
        descriptor.floating_point_range = [
            FloatingPointRange(
                from_value=float(value_range[0]), to_value=float(value_range[1]), step=0.0
            )
        ]
    return descriptor


class CallSlot:
    """At most one asynchronous call of one service, with a wall-clock deadline."""

    def __init__(self, node: Node, client: Client, timeout_s: float, clock: Clock) -> None:
        """Wrap `client`; deadlines are measured on `clock` (steady)."""
        self._node = node
        self._client = client
        self._timeout_ns = int(timeout_s * 1e9)
        self._clock = clock
        self._future: Future | None = None
        self._deadline_ns = 0
        self._on_response: Callable[[Any], None] | None = None
        self._next_wait_log_ns = 0

    @property
    def busy(self) -> bool:
        """True while a call is in flight."""
        return self._future is not None

    def call(self, request: Any, on_response: Callable[[Any], None]) -> bool:
        """Send `request` if the service is up; `on_response(response or None)` follows."""
        if self.busy:
            return True
        now_ns = self._clock.now().nanoseconds
        if not self._client.service_is_ready():
            if now_ns >= self._next_wait_log_ns:
                self._next_wait_log_ns = now_ns + int(LOG_THROTTLE_S * 1e9)
                self._node.get_logger().warning(f'waiting for service {self._client.srv_name}')
            return False
        self._next_wait_log_ns = 0
        self._on_response = on_response
        self._deadline_ns = now_ns + self._timeout_ns
        self._future = self._client.call_async(request)
        self._future.add_done_callback(self._done)
        return True

    def check_timeout(self) -> None:
        """Give up a call past its deadline: forget it and report None."""
        if self._future is None or self._clock.now().nanoseconds < self._deadline_ns:
            return
        # Only forget the future: a late answer then completes it and _done ignores it. With
        # client.remove_pending_request() that late answer crashes this Jazzy wheel's
        # EventsExecutor ('Unable to convert call argument', measured).
        self._future = None
        self._node.get_logger().error(f'{self._client.srv_name} did not answer in time')
        self._on_response(None)

    def _done(self, future: Future) -> None:
        """Hand the response of the current call over (stale futures are ignored)."""
        if future is not self._future:
            return
        self._future = None
        self._on_response(future.result())


class RobotSupervisorNode(Node):
    """Runs the campaign: reset at a rim point, record, walk, stop on a deviation, repeat."""

    def __init__(self) -> None:
        """Parameters, QoS, publishers, subscriptions, clients, timers (in this order)."""
        super().__init__(NODE_NAME)
        self._default_to_sim_time()
        self._declare_parameters()
        param = self._param
        self._terrain = read_terrain_info(param('terrain_file'))
        self._thresholds = DeviationThresholds(
            **{name: param(name) for name in THRESHOLD_PARAMETERS}
        )
        check_rim_fits(self._terrain, param('rim_diameter_m'), self._thresholds.edge_margin_m)
        self._runs = RunList(
            param('seed'), param('rim_diameter_m'), parse_run_indices(param('runs'))
        )
        self._lockstep = param('lockstep')
        self._clearance = Clearance(param('grant_window_s'))
        self._end_stamp_s = 0.0  # stamp of the state that ended the run being stopped
        self._behind_since_ns: int | None = None
        self._run_origin_ns = 0  # lockstep: the run's start; stamps count from it
        self._placement: Placement | None = None  # drawn, not yet sent
        self._touchdowns = TouchdownCounter()
        self._monitor = DeviationMonitor(
            self._thresholds, self._terrain.half_extent_x_m, self._terrain.half_extent_y_m
        )
        self._machine = RunStateMachine(param('max_start_attempts'), param('max_stop_attempts'))
        self._walk_speed_mps = param('walk_speed_mps')
        self._status_file = param('status_file')
        self._real_time_factor = param('real_time_factor')
        self._rtf_pending = bool(param('simulator_node'))
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)

        self._cmd_vel_pub = self.create_publisher(Twist, 'cmd_vel', CMD_VEL_QOS)
        self._grant_pub = self.create_publisher(SimGrant, 'sim_grant', GRANT_QOS)
        # Raw: the struct codec decodes a state ~15x faster than rclpy's deserialization.
        self.create_subscription(
            QuadrupedState, 'quadruped_state', self._on_state, STATE_QOS, raw=True
        )

        timeout_s = param('service_timeout_s')

        def slot(srv_type: Any, name: str) -> CallSlot:
            return CallSlot(self, self.create_client(srv_type, name), timeout_s, self._steady)

        self._reset = slot(ResetRobot, 'reset_robot')
        self._start = slot(StartRecording, 'start_recording')
        self._stop = slot(StopRecording, 'stop_recording')
        self._set_rtf = (
            slot(SetParameters, f'{param("simulator_node")}/set_parameters')
            if self._rtf_pending
            else None
        )

        self.create_timer(1.0 / param('cmd_vel_rate_hz'), self._publish_cmd_vel)  # sim time
        self.create_timer(TICK_PERIOD_S, self._advance, clock=self._steady)
        if self._status_file:
            self.create_timer(param('status_period_s'), self._write_status, clock=self._steady)
            self._write_status()
        else:
            self.get_logger().warning('status_file is empty: no status file is written')
        self.get_logger().info(
            f'terrain {self._terrain.terrain_id} (+-{self._terrain.half_extent_x_m:.2f} x '
            f'+-{self._terrain.half_extent_y_m:.2f} m), {self._thresholds}'
        )

    def _default_to_sim_time(self) -> None:
        """Use sim time unless use_sim_time was given on the command line or in a params file."""
        # rclpy has no public accessor for the command-line overrides; constructor overrides
        # would win over the command line, so set the default here instead.
        if 'use_sim_time' not in getattr(self, '_parameter_overrides', {}):
            self.set_parameters([Parameter('use_sim_time', value=True)])

    def _declare_parameters(self) -> None:
        """Declare every parameter with its description, unit and range."""
        defaults = DeviationThresholds()
        table: list[tuple[str, Any, ParameterDescriptor]] = [
            (
                'terrain_file',
                '',
                _descriptor(
                    'terrain PNG (or its JSON sidecar) the simulator loaded; gives the terrain id '
                    '(file stem) and the edge. Required'
                ),
            ),
            ('seed', 0, _descriptor('seed of the random rim placements', (0, 2**31 - 1), True)),
            (
                'runs',
                '',
                _descriptor(
                    'comma-separated indices of the numbered runs to do (placements from seed and '
                    'index), then stop; empty = endless runs'
                ),
            ),
            (
                'lockstep',
                False,
                _descriptor(
                    'grant the simulator sim time on sim_grant and reset only once it is held '
                    '(the simulator must run with lockstep:=true too)'
                ),
            ),
            (
                'grant_window_s',
                GRANT_WINDOW_S,
                _descriptor(
                    'lockstep: how far past the last judged state the simulator may run, s sim '
                    'time',
                    (0.01, 60.0),
                ),
            ),
            (
                'status_file',
                '',
                _descriptor(
                    'JSON status file for the process supervisor, replaced atomically; empty = '
                    'none'
                ),
            ),
            (
                'real_time_factor',
                0.0,
                _descriptor(
                    'real-time factor set on the simulator at start-up (thesis 3.1.4 used 3); '
                    '0 = as fast as possible',
                    (0.0, 1000.0),
                ),
            ),
            (
                'simulator_node',
                '/simulator',
                _descriptor(
                    'node whose real_time_factor parameter is set; empty = leave it alone'
                ),
            ),
            (
                'walk_speed_mps',
                WALK_SPEED_MPS,
                _descriptor('forward speed commanded on cmd_vel while walking, m/s', (0.0, 2.0)),
            ),
            (
                'rim_diameter_m',
                RIM_DIAMETER_M,
                _descriptor(
                    'diameter of the start circle around the terrain centre, m (thesis 3.1.4)',
                    (0.1, 1000.0),
                ),
            ),
            (
                'cmd_vel_rate_hz',
                CMD_VEL_RATE_HZ,
                _descriptor('rate of cmd_vel messages, Hz of sim time', (0.1, 100.0)),
            ),
            (
                'status_period_s',
                STATUS_PERIOD_S,
                _descriptor('period of status file writes, s of wall time', (0.05, 1.0)),
            ),
            (
                'service_timeout_s',
                SERVICE_TIMEOUT_S,
                _descriptor(
                    'a service call unanswered for this long counts as failed, s of wall time',
                    (0.1, 600.0),
                ),
            ),
            (
                'max_start_attempts',
                MAX_START_ATTEMPTS,
                _descriptor(
                    'start_recording failures in a row before resetting to a new point, count',
                    (1, 1000),
                    True,
                ),
            ),
            (
                'max_stop_attempts',
                MAX_STOP_ATTEMPTS,
                _descriptor(
                    'stop_recording failures in a row before giving the run up, count',
                    (1, 1000),
                    True,
                ),
            ),
        ]
        for name, (description, value_range) in THRESHOLD_PARAMETERS.items():
            default = getattr(defaults, name)
            table.append(
                (name, default, _descriptor(description, value_range, isinstance(default, int)))
            )
        for name, default, descriptor in table:
            self.declare_parameter(name, default, descriptor)

    def _param(self, name: str) -> Any:
        """Value of a declared parameter."""
        return self.get_parameter(name).value

    # --- callbacks -----------------------------------------------------------------------

    def _on_state(self, data: bytes) -> None:
        """Feed the monitor while walking; on a deviation stop walking and stop the run."""
        walking = self._machine.state is RunState.WALKING
        if not (walking or self._lockstep):
            return
        try:
            view = read_judged_state(data)  # only the judged fields, at fixed offsets
        except StateDecodeError as err:
            self.get_logger().error(
                f'ignoring a quadruped_state: {err}', throttle_duration_sec=LOG_THROTTLE_S
            )
            return
        stamp_s = view.stamp_s
        if self._lockstep:
            self._clearance.saw_state(stamp_s)
        if not walking:
            if self._machine.state is RunState.RESETTING and self._clearance.sim_held():
                self._advance()  # the reset waited for the simulator to stand still
            return
        sample = view.sample(self._run_origin_ns)
        self._touchdowns.update(sample.feet_in_contact)
        reason = self._monitor.update(sample)
        if reason is None:
            if self._lockstep:
                self._grant(self._clearance.judged(stamp_s))
            return
        self._clearance.end_run()
        self._end_stamp_s = stamp_s
        self._machine.deviation(str(reason))
        self._cmd_vel_pub.publish(Twist())
        self.get_logger().info(
            f'run {self._machine.current_run_id} ends: {reason} at x={sample.x_m:.2f} '
            f'y={sample.y_m:.2f} m, sim t={stamp_s:.2f} s'
        )
        self._advance()

    def _grant(self, until_s: float | None) -> None:
        """Publish a new limit (None: nothing new) with the run's command."""
        if until_s is None:
            return
        self._grant_pub.publish(
            SimGrant(
                run_start_s=self._clearance.run_start_s,
                until_s=until_s,
                linear_x=self._walk_speed_mps,
                angular_z=0.0,
            )
        )

    def _publish_cmd_vel(self) -> None:
        """Repeat the walk command while walking, a stand command otherwise."""
        twist = Twist()
        if self._machine.state is RunState.WALKING:
            twist.linear.x = self._walk_speed_mps
        self._cmd_vel_pub.publish(twist)

    def _advance(self) -> None:
        """Issue the call the current state waits for (if not in flight); enforce time-outs."""
        for slot in (self._reset, self._start, self._stop, self._set_rtf):
            if slot is not None:
                slot.check_timeout()
        if self._rtf_pending:
            self._set_rtf.call(self._rtf_request(), self._on_rtf_done)
        state = self._machine.state
        if state is RunState.IDLE:
            self._machine.begin()
            state = self._machine.state
        if state is RunState.RESETTING and self._runs.done:
            self._machine.finish()
            self.get_logger().info('all runs of this graph are done')
        elif state is RunState.RESETTING and self._lockstep and not self._clearance.sim_held():
            pass  # the simulator runs out its last grant first: the reset time is then fixed
        elif state is RunState.RESETTING and not self._reset.busy:
            # Draw only when the call goes out: the placements depend on the seed alone.
            placement = self._placement = self._placement or self._runs.next_placement()
            request = ResetRobot.Request(x=placement.x_m, y=placement.y_m, yaw=placement.yaw_rad)
            if self._reset.call(request, self._on_reset_done) and not self._runs.numbered:
                self._placement = None
                self.get_logger().info(
                    f'reset to x={placement.x_m:.3f} y={placement.y_m:.3f} m, '
                    f'yaw={math.degrees(placement.yaw_rad):.1f} deg'
                )
        elif state is RunState.STARTING_RECORDING:
            start_s = self._clearance.sim_time_s if self._lockstep else 0.0
            self._start.call(
                StartRecording.Request(
                    terrain_id=self._terrain.terrain_id,
                    run_label=self._runs.label(),
                    start_stamp_s=start_s,
                ),
                self._on_start_done,
            )
        elif state is RunState.STOPPING:
            self._stop.call(
                StopRecording.Request(
                    reason=self._machine.stop_reason, end_stamp_s=self._end_stamp_s
                ),
                self._on_stop_done,
            )

    def _on_reset_done(self, response: ResetRobot.Response | None) -> None:
        """Robot placed: start the recording; refused: another point."""
        if response is not None and response.success:
            self._machine.reset_succeeded()
        else:
            why = 'no answer' if response is None else response.message
            if response is not None:
                self._placement = None  # refused: this point never works
            # Numbered runs retry an unanswered reset, or a start given up, at the same point:
            # the run must not depend on how long a service took.
            self.get_logger().warning(f'reset_robot failed ({why}); trying again')
            self._machine.reset_failed()
        self._advance()

    def _on_start_done(self, response: StartRecording.Response | None) -> None:
        """Recording started: walk; refused: retry (or reset afresh)."""
        if response is not None and response.success:
            self._machine.start_succeeded(response.recording_id)
            self._placement = None
            self._monitor.begin_run()
            self._touchdowns.reset()
            self._publish_cmd_vel()
            if self._lockstep:
                self._grant(self._clearance.begin_run())
                self._run_origin_ns = round(self._clearance.run_start_s * 1e9)
            self.get_logger().info(f'run {response.recording_id} started: walking')
        else:
            why = 'no answer' if response is None else response.message
            state = self._machine.start_failed()
            self.get_logger().warning(f'start_recording failed ({why}); next: {state}')
        self._advance()

    def _on_stop_done(self, response: StopRecording.Response | None) -> None:
        """Run written: count it and begin the next; refused: retry (or give it up)."""
        if response is not None and response.behind and self._recorder_may_catch_up():
            return  # the recorder has not got the run's last state yet: ask again next tick
        self._behind_since_ns = None
        if response is not None and response.success:
            run_id = self._machine.current_run_id
            self._machine.stop_succeeded(response.footholds_recorded)
            self._runs.finished()
            self._touchdowns.reset()
            self.get_logger().info(
                f'run {run_id} stopped ({self._machine.last_stop_reason}): '
                f'{response.footholds_recorded} footholds, {list(response.paths_written)}'
            )
            if self._status_file:  # at once: a graph whose last run this was is stopped now
                self._write_status()
        else:
            why = 'no answer' if response is None else response.message
            state = self._machine.stop_failed()
            if self._machine.current_run_id is None:  # given up: the run is lost
                self._runs.finished()
                self._touchdowns.reset()
            self.get_logger().error(f'stop_recording failed ({why}); next: {state}')
        self._advance()

    def _recorder_may_catch_up(self) -> bool:
        """True while a recorder that is behind has had less than the service time-out."""
        now_ns = self._steady.now().nanoseconds
        if self._behind_since_ns is None:
            self._behind_since_ns = now_ns
        return now_ns - self._behind_since_ns < self._param('service_timeout_s') * 1e9

    def _rtf_request(self) -> SetParameters.Request:
        """SetParameters request for the simulator's real_time_factor."""
        value = ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=float(self._real_time_factor)
        )
        return SetParameters.Request(
            parameters=[ParameterMsg(name='real_time_factor', value=value)]
        )

    def _on_rtf_done(self, response: SetParameters.Response | None) -> None:
        """Log the outcome; only a missing answer is retried (a refusal would be again)."""
        if response is None:
            return
        self._rtf_pending = False
        result = response.results[0] if response.results else None
        if result is not None and result.successful:
            self.get_logger().info(f'simulator real_time_factor set to {self._real_time_factor}')
        else:
            reason = result.reason if result is not None else 'empty response'
            self.get_logger().error(f'simulator refused real_time_factor: {reason}')

    def _write_status(self) -> None:
        """Replace the status file (wall_time is the one wall-clock value in it)."""
        machine = self._machine
        status = SupervisorStatus(
            wall_time=time.time(),
            sim_time_s=self.get_clock().now().nanoseconds * 1e-9,
            runs_started=machine.runs_started,
            runs_completed=machine.runs_completed,
            footholds_recorded=machine.footholds_recorded + self._touchdowns.count,
            current_run_id=machine.current_run_id,
            last_stop_reason=machine.last_stop_reason,
        )
        try:
            write_status_file(self._status_file, status)
        except StatusFileError as err:
            self.get_logger().error(str(err), throttle_duration_sec=LOG_THROTTLE_S)


def main(args: list[str] | None = None) -> int:
    """Run the node on an EventsExecutor (quadruped_state may arrive at 1-2 kHz)."""
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = RobotSupervisorNode()
        executor = EventsExecutor()
        executor.add_node(node)
        # Bounded slices: in this Jazzy wheel EventsExecutor.spin() and spin_once() without a
        # timeout never run timers nor see SIGINT (measured); a slice serves all events in it.
        spin_events(executor, SPIN_SLICE_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (SupervisorError, InvalidParameterTypeException, InvalidParameterValueException) as err:
        rclpy.logging.get_logger(NODE_NAME).fatal(str(err))
        code = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    raise SystemExit(main())
