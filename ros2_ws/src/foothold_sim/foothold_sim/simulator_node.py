"""Simulator node: PyBullet world, crawl gait, /clock and quadruped_state on sim time."""

from __future__ import annotations

import rclpy
from geometry_msgs.msg import Twist
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from std_srvs.srv import Empty

from foothold_msgs.msg import QuadrupedState, SimGrant, SwingTarget
from foothold_msgs.srv import ResetRobot
from foothold_msgs_py.input_checks import (
    RejectionLog,
    bad_start_parameter,
    non_finite,
    start_up_parameter_errors,
)
from foothold_sim.errors import FootholdSimError
from foothold_sim.exploration import MAX_EXPLORE_RADIUS_M, explore_radius_problem, run_seed
from foothold_sim.gait import POSTURE_LEVEL, POSTURES, GaitConfig
from foothold_sim.lockstep import Grant, LockstepGate
from foothold_sim.pacing import RealTimePacer, checked_real_time_factor
from foothold_sim.robot_description import robot_urdf
from foothold_sim.selection_hook import attach_exploration, attach_selection
from foothold_sim.state import HealthStatus
from foothold_sim.state_message import sim_stamp, to_cdr
from foothold_sim.terrain import load_terrain
from foothold_sim.world import PhysicsConfig, SimWorld

# Reliable KEEP_ALL: a recorder slower than the simulator slows it down instead of losing
# states (the same QoS as foothold_recorder.topics.RECORDING_QOS).
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10)
GRANT_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
# Latched like robot_state_publisher's: viewers and the recorder joining later still get it.
DESCRIPTION_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
HEALTH_LOG_PERIOD_S = 5.0
# One executor pass costs about 1 ms even with nothing to do, as much as 4 physics steps:
# serve callbacks once per 10 states (0.1 s of sim time, ~10 ms of wall time at 10x).
STATES_PER_SPIN = 10
# Wall time one executor wait lasts while paused or held by the lockstep gate.
HELD_SPIN_TIMEOUT_S = 0.05


def _descriptor(
    description: str, low: float | None = None, high: float | None = None
) -> ParameterDescriptor:
    ranges = [] if low is None else [FloatingPointRange(from_value=low, to_value=high)]
    return ParameterDescriptor(description=description, floating_point_range=ranges)


class SimulatorNode(Node):
    """Thin adapter around SimWorld; `advance()` is called by main() as fast as allowed."""

    def __init__(self) -> None:
        super().__init__('simulator')
        defaults = PhysicsConfig()
        self.declare_parameter(
            'terrain_file',
            '',
            ParameterDescriptor(
                description='Terrain <id>.png (with its <id>.json sidecar) to load at start.'
            ),
        )
        self.declare_parameter(
            'physics_timestep_s',
            defaults.timestep_s,
            _descriptor('Physics step, s.', 0.0005, 0.005),
        )
        self.declare_parameter(
            'publish_rate_hz',
            100.0,
            _descriptor('quadruped_state rate, Hz of sim time.', 1.0, 1000.0),
        )
        self.declare_parameter(
            'clock_rate_hz',
            20.0,
            _descriptor(
                '/clock rate, Hz of sim time (at most publish_rate_hz); sim-time timers of other '
                'nodes tick at this resolution.',
                1.0,
                1000.0,
            ),
        )
        self.declare_parameter(
            'real_time_factor',
            0.0,
            _descriptor(
                'Sim seconds per wall second; 0 = as fast as possible. Settable at run time.',
                0.0,
                1000.0,
            ),
        )
        self.declare_parameter('seed', 0, ParameterDescriptor(description='Random seed.'))
        self.declare_parameter(
            'foothold_selection',
            'nominal',
            ParameterDescriptor(
                description="'nominal' (the gait's own footholds) or the ScoreFootholds service "
                'to choose them with, e.g. /score_footholds (docs/closed_loop.md).'
            ),
        )
        self.declare_parameter(
            'explore_radius_m',
            0.0,
            _descriptor(
                "Send each swing to a seeded random candidate of the foothold selector's grid "
                'within this radius of the nominal foothold (passing its reach and support '
                'filters), m; 0 = nominal footholds. Read at start.',
                0.0,
                MAX_EXPLORE_RADIUS_M,
            ),
        )
        self.declare_parameter(
            'gait_posture',
            POSTURE_LEVEL,
            ParameterDescriptor(
                description="Crawl trunk posture: 'level' (default) or 'slope' (tilted with the "
                'plane of the stance feet, docs/closed_loop.md). Read at start.'
            ),
        )
        self.declare_parameter(
            'lockstep',
            False,
            ParameterDescriptor(
                description='Step only as far as the robot supervisor granted on sim_grant, and '
                'take the command from the grants (docs/simulator.md). Read at start.'
            ),
        )
        self.declare_parameter(
            'lockstep_subscribers',
            2,
            ParameterDescriptor(
                description='lockstep: publish no state before this many quadruped_state readers '
                'are matched (robot supervisor and recorder). Read at start.'
            ),
        )
        terrain_file = self.get_parameter('terrain_file').value
        if not terrain_file:
            raise SystemExit(
                'simulator: parameter terrain_file is required '
                '(--ros-args -p terrain_file:=terrains/terrain_000.png)'
            )
        try:
            terrain = load_terrain(terrain_file)
        except FootholdSimError as err:
            raise SystemExit(f'simulator: {err}') from err
        timestep_s = float(self.get_parameter('physics_timestep_s').value)
        posture = self.get_parameter('gait_posture').value
        if posture not in POSTURES:
            known = ', '.join(POSTURES)
            raise SystemExit(
                f'simulator: gait_posture {posture!r} is not known; use one of {known}'
            )
        self.world = SimWorld(
            terrain,
            PhysicsConfig(timestep_s=timestep_s),
            seed=int(self.get_parameter('seed').value),
            gait_config=None if posture == POSTURE_LEVEL else GaitConfig(posture=posture),
        )
        rate_hz = float(self.get_parameter('publish_rate_hz').value)
        self.steps_per_publish = max(1, round(1.0 / (rate_hz * timestep_s)))
        clock_rate_hz = min(float(self.get_parameter('clock_rate_hz').value), rate_hz)
        self.states_per_clock = max(1, round(rate_hz / clock_rate_hz))
        # Once unhealthy, a state stays flagged until reset_robot: physics that exploded once
        # is not trusted again even if its velocities come back.
        self._unhealthy: tuple[HealthStatus, str] | None = None
        selection = self.get_parameter('foothold_selection').value
        self.scorer_wait = attach_selection(self, self.world, selection)
        explore_radius_m = float(self.get_parameter('explore_radius_m').value)
        problem = explore_radius_problem(explore_radius_m)
        if problem is not None:
            raise SystemExit(f'simulator: {problem}')
        self._seed = int(self.get_parameter('seed').value)
        try:
            self.explorer, self.targets = attach_exploration(
                self, self.world, selection, explore_radius_m, self._seed
            )
        except FootholdSimError as err:
            raise SystemExit(f'simulator: {err}') from err
        self.pacer = RealTimePacer(float(self.get_parameter('real_time_factor').value))
        self.paused = False
        self.sequence = 0
        self.gate = LockstepGate(
            bool(self.get_parameter('lockstep').value),
            self.world.time_s,
            int(self.get_parameter('lockstep_subscribers').value),
        )
        self._last_health_log_s = -HEALTH_LOG_PERIOD_S
        self.rejections = RejectionLog(self.get_logger().warning)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._state_publisher = self.create_publisher(QuadrupedState, 'quadruped_state', STATE_QOS)
        self._clock_publisher = self.create_publisher(Clock, '/clock', CLOCK_QOS)
        self._target_publisher = self.create_publisher(SwingTarget, 'swing_target', STATE_QOS)
        self._description_publisher = self.create_publisher(
            String, 'robot_description', DESCRIPTION_QOS
        )
        self._description_publisher.publish(String(data=robot_urdf(self.world.robot)))
        self.create_subscription(Twist, 'cmd_vel', self._on_cmd_vel, 10)
        self.create_subscription(SimGrant, 'sim_grant', self._on_grant, GRANT_QOS)
        self.create_service(ResetRobot, 'reset_robot', self._reset_robot)
        self.create_service(Empty, 'pause_physics', self._pause)
        self.create_service(Empty, 'unpause_physics', self._unpause)
        self.get_logger().info(
            f'terrain {terrain.terrain_id}, step {timestep_s * 1e3:.2f} ms, '
            f'{self.steps_per_publish} steps per state, real-time factor {self.pacer.factor}'
        )

    @property
    def held(self) -> bool:
        """True while paused, or while the lockstep gate holds the next state back."""
        next_s = self.world.time_s + self.steps_per_publish * self.world.config.timestep_s
        readers = self._state_publisher.get_subscription_count() if self.gate.enabled else 0
        return self.paused or not self.gate.may_advance(next_s, readers)

    def advance(self) -> bool:
        """Step one publishing period, then publish the state and the clock; False if held."""
        if self.held:
            return False
        self.world.step(self.steps_per_publish)
        if self._unhealthy is None:
            state, status, reason = self.world.state_and_health()
            if status is not HealthStatus.OK:
                self._unhealthy = status, reason
        else:
            state = self.world.state()
            status, reason = self._unhealthy
        if status is not HealthStatus.OK:
            self._log_unhealthy(reason)
        self.sequence += 1
        if self.sequence % self.states_per_clock == 0:
            clock = Clock()
            clock.clock.sec, clock.clock.nanosec = sim_stamp(state.time_s)
            self._clock_publisher.publish(clock)
        self._publish_targets(state.time_s)
        self._state_publisher.publish(to_cdr(state, self.sequence, status, reason))
        self.pacer.wait(self.world.time_s)
        return True

    def _publish_targets(self, time_s: float) -> None:
        """Publish the swings that started in this period (stamped with its state's time)."""
        radius = self.world.robot.foot_radius_m
        for target in self.targets.drain():
            msg = SwingTarget()
            msg.header.stamp.sec, msg.header.stamp.nanosec = sim_stamp(time_s)
            msg.header.frame_id = 'world'
            msg.foot_id = target.foot_id
            for point, (x, y) in (
                (msg.nominal, target.nominal_xy),
                (msg.commanded, target.commanded_xy),
            ):
                point.x, point.y = x, y
                point.z = float(self.world.terrain.height_at(x, y)) + radius  # as the gait's
            self._target_publisher.publish(msg)

    def _log_unhealthy(self, reason: str) -> None:
        now = self.world.time_s
        if now - self._last_health_log_s >= HEALTH_LOG_PERIOD_S:
            self._last_health_log_s = now
            self.get_logger().error(
                f'simulation unhealthy at t={now:.2f} s: {reason}; states '
                'are flagged until the next reset_robot'
            )

    def _on_cmd_vel(self, msg: Twist) -> None:
        bad = non_finite(**{'linear.x': msg.linear.x, 'angular.z': msg.angular.z})
        if bad is not None:
            self.rejections.reject('cmd_vel_not_finite', f'{bad}; the message is dropped')
            return
        if self.gate.takes_cmd_vel:
            self.world.set_command(msg.linear.x, msg.angular.z)

    def _on_grant(self, msg: SimGrant) -> None:
        bad = non_finite(
            run_start_s=msg.run_start_s,
            until_s=msg.until_s,
            linear_x=msg.linear_x,
            angular_z=msg.angular_z,
        )
        if bad is not None:
            self.rejections.reject('sim_grant_not_finite', f'{bad}; the grant is dropped')
            return
        if self.gate.on_grant(Grant(msg.run_start_s, msg.until_s, msg.linear_x, msg.angular_z)):
            self.world.set_command(*self.gate.command)

    def _reset_robot(
        self, request: ResetRobot.Request, response: ResetRobot.Response
    ) -> ResetRobot.Response:
        bad = non_finite(x=request.x, y=request.y, yaw=request.yaw)
        if bad is not None:
            self.rejections.reject('reset_robot_not_finite', bad)
            response.success, response.message = False, f'{bad}: x, y and yaw must be finite'
            return response
        try:
            self.world.reset_robot(request.x, request.y, request.yaw)
        except FootholdSimError as err:
            response.success, response.message = False, str(err)
            return response
        self.world.set_command(0.0, 0.0)
        self.targets.drain()  # swings of the run before belong to no foothold of this one
        if self.explorer is not None:
            self.explorer.reseed(run_seed(self._seed, request.x, request.y, request.yaw))
        self.gate.on_reset(self.world.time_s)
        self._unhealthy = None
        self.pacer.set_factor(self.pacer.factor)
        response.success = True
        response.message = f'robot at ({request.x:.2f}, {request.y:.2f}), yaw {request.yaw:.2f}'
        return response

    def _pause(self, request: Empty.Request, response: Empty.Response) -> Empty.Response:
        self.paused = True
        return response

    def _unpause(self, request: Empty.Request, response: Empty.Response) -> Empty.Response:
        self.paused = False
        self.pacer.set_factor(self.pacer.factor)
        return response

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        for parameter in parameters:
            if parameter.name == 'real_time_factor':
                try:
                    self.pacer.set_factor(checked_real_time_factor(parameter.value))
                except (TypeError, ValueError) as err:
                    return SetParametersResult(successful=False, reason=str(err))
                self.get_logger().info(f'real-time factor {self.pacer.factor}')
            elif parameter.name in (
                'terrain_file',
                'physics_timestep_s',
                'publish_rate_hz',
                'clock_rate_hz',
                'seed',
                'lockstep',
                'lockstep_subscribers',
                'foothold_selection',
                'explore_radius_m',
            ):
                return SetParametersResult(
                    successful=False,
                    reason=f'{parameter.name} is read at start only; '
                    'restart the simulator to change it',
                )
        return SetParametersResult(successful=True)

    def destroy_node(self) -> None:
        if self.explorer is not None:
            self.get_logger().info(
                f'exploration: {self.explorer.fallbacks} swings kept their nominal foothold '
                '(no candidate passed the reach and support filters)'
            )
        if self.scorer_wait is not None:
            self.get_logger().info(self.scorer_wait.summary())
            self.scorer_wait.close()
        self.world.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    try:
        node = SimulatorNode()
    except start_up_parameter_errors() as err:
        rclpy.try_shutdown()
        raise bad_start_parameter('simulator', err) from None
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=HELD_SPIN_TIMEOUT_S if node.held else 0.0)
            for _ in range(STATES_PER_SPIN):
                if not node.advance():
                    break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise  # a real failure; after a shutdown signal, publishing just races it
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
