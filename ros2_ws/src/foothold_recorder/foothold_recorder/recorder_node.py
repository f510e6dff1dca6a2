"""Recorder node: start/stop services; each run becomes one JSON recording and one MCAP bag."""

from __future__ import annotations

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from foothold_msgs.srv import StartRecording, StopRecording
from foothold_msgs_py.disk_full import DISK_FULL_EXIT_CODE
from foothold_msgs_py.event_spin import spin_events
from foothold_msgs_py.input_checks import (
    RejectionLog,
    bad_start_parameter,
    identifier_problem,
    reason_problem,
    start_only_problem,
    start_up_parameter_errors,
)
from foothold_recorder.errors import DiskFullError, OutputDirError, RecorderBehind
from foothold_recorder.run_session import RecorderConfig, RecorderSession, RequestRefused
from foothold_recorder.topics import (
    CMD_VEL_TOPIC,
    LATCHED_QOS,
    RECORDING_QOS,
    STATE_TOPIC,
    SWING_TARGET_TOPIC,
    OccupancyGrid,
    QuadrupedState,
    String,
    SwingTarget,
    Twist,
)
from foothold_recorder.viewer_messages import ROBOT_DESCRIPTION_TOPIC, SCORES_TOPIC

SPIN_TIMEOUT_S = 0.1
START_ONLY_PARAMETERS = frozenset({'output_dir', 'terrain_dir', 'viewer_topics', 'bag_states'})


class RecorderNode(Node):
    """Thin adapter: raw messages and service calls in, one call into RecorderSession each."""

    def __init__(self) -> None:
        super().__init__('recorder')
        self.declare_parameter(
            'output_dir',
            '',
            ParameterDescriptor(
                description='Directory the runs are written to (created if missing).'
            ),
        )
        self.declare_parameter(
            'terrain_dir',
            '',
            ParameterDescriptor(
                description='Directory of <terrain_id>.png/.json; when set, start_recording '
                'refuses terrain ids that are not in it.'
            ),
        )
        self.declare_parameter(
            'reproducible',
            False,
            ParameterDescriptor(
                description='Numbered campaign runs: name runs run_<run_label>_<terrain_id>, and '
                'drop (not write) a run cut short by a shutdown.'
            ),
        )
        self.declare_parameter(
            'viewer_topics',
            True,
            ParameterDescriptor(
                description='Write the viewer topics (/tf, /joint_states, /robot_description, '
                '/footholds, /terrain, /foothold_scores) into every bag (docs/viewer.md); '
                'false: the state and cmd_vel only.'
            ),
        )
        self.declare_parameter(
            'bag_states',
            False,
            ParameterDescriptor(
                description='Write the /quadruped_state stream into every bag too (the bag then '
                'replays and rebuilds the run alone, about 55 kB more per foothold); false: the '
                'JSON recording holds the states, the bag the viewer topics and /cmd_vel.'
            ),
        )
        output_dir = self.get_parameter('output_dir').value
        if not output_dir:
            raise SystemExit(
                'recorder: parameter output_dir is required '
                '(--ros-args -p output_dir:=/path/to/recordings)'
            )
        try:
            self._session = RecorderSession(
                RecorderConfig(
                    output_dir=output_dir,
                    terrain_dir=self.get_parameter('terrain_dir').value or None,
                    reproducible=bool(self.get_parameter('reproducible').value),
                    viewer_topics=bool(self.get_parameter('viewer_topics').value),
                    bag_states=bool(self.get_parameter('bag_states').value),
                )
            )
        except OutputDirError as err:  # the node is the shell: it turns errors into an exit
            raise SystemExit(f'recorder: {err}') from err

        self.create_subscription(
            QuadrupedState, STATE_TOPIC, self._on_state, RECORDING_QOS, raw=True
        )
        self.create_subscription(Twist, CMD_VEL_TOPIC, self._on_cmd_vel, RECORDING_QOS, raw=True)
        self.create_subscription(
            SwingTarget, SWING_TARGET_TOPIC, self._on_swing_target, RECORDING_QOS
        )
        if self._session.viewer is not None:
            self.create_subscription(
                String, ROBOT_DESCRIPTION_TOPIC, self._on_description, LATCHED_QOS, raw=True
            )
            self.create_subscription(
                OccupancyGrid, SCORES_TOPIC, self._session.on_scores, LATCHED_QOS, raw=True
            )
        self._rejections = RejectionLog(self.get_logger().warning)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.create_service(StartRecording, 'start_recording', self._start)
        self.create_service(StopRecording, 'stop_recording', self._stop)
        self.get_logger().info(f'recording into {self._session.config.output_dir}')

    def _on_state(self, data: bytes) -> None:
        try:
            self._session.on_state(data)
        except DiskFullError as err:
            self._exit_on_full_disk(err)

    def _on_cmd_vel(self, data: bytes) -> None:
        try:
            self._session.on_cmd_vel(data)
        except DiskFullError as err:
            self._exit_on_full_disk(err)

    def _exit_on_full_disk(self, err: DiskFullError) -> None:
        """The run in progress is gone already: stop the graph with the disk-full exit code.

        Recording on would fill the disk again; the process supervisor reads the code and
        stops the campaign instead of restarting the graph (foothold_msgs_py.disk_full).
        """
        self.get_logger().error(f'recorder: {err}')
        raise SystemExit(DISK_FULL_EXIT_CODE)

    def _on_swing_target(self, msg: SwingTarget) -> None:
        n, c = msg.nominal, msg.commanded
        self._session.on_swing_target(
            msg.foot_id,
            msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9,
            (n.x, n.y, n.z),
            (c.x, c.y, c.z),
        )

    def _on_description(self, data: bytes) -> None:
        problem = self._session.on_robot_description(data)
        if problem is not None:
            self.get_logger().warning(problem)
        self._log_viewer_problems()

    def _log_viewer_problems(self) -> None:
        viewer = self._session.viewer
        while viewer is not None and viewer.problems:
            self.get_logger().warning(viewer.problems.pop(0))

    def _start(
        self, request: StartRecording.Request, response: StartRecording.Response
    ) -> StartRecording.Response:
        problem = identifier_problem('terrain_id', request.terrain_id) or identifier_problem(
            'run_label', request.run_label, allow_empty=True
        )
        if problem is not None:
            self._rejections.reject('start_recording_bad_id', problem)
            response.success, response.message = False, f'{problem} (nothing was changed)'
            return response
        try:
            response.recording_id = self._session.start(
                request.terrain_id, request.run_label, request.start_stamp_s
            )
            response.success, response.message = True, f'recording {response.recording_id}'
            self.get_logger().info(response.message)
            self._log_viewer_problems()
        except DiskFullError as err:
            self._exit_on_full_disk(err)
        except RequestRefused as err:
            response.success, response.message = False, str(err)
            self.get_logger().warning(f'start_recording refused: {err}')
        return response

    def _stop(
        self, request: StopRecording.Request, response: StopRecording.Response
    ) -> StopRecording.Response:
        problem = reason_problem(request.reason)
        if problem is not None:
            self._rejections.reject('stop_recording_bad_reason', problem)
            response.success, response.message = False, f'{problem} (still recording)'
            return response
        try:
            result = self._session.stop(request.reason or 'requested', request.end_stamp_s)
        except RecorderBehind as err:
            response.success, response.behind, response.message = False, True, str(err)
            return response
        except DiskFullError as err:
            self._exit_on_full_disk(err)
        except RequestRefused as err:
            response.success, response.message = False, str(err)
            self.get_logger().warning(f'stop_recording refused: {err}')
            return response
        response.success = True
        response.footholds_recorded = result.footholds
        response.paths_written = [str(p) for p in result.paths]
        response.message = (
            f'{result.run_id}: {result.footholds} footholds, '
            f'{result.dropped} messages dropped, reason {result.reason}'
        )
        self.get_logger().info(response.message)
        return response

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        """Refuse changes of the start-only parameters instead of ignoring them silently."""
        reason = start_only_problem(parameters, START_ONLY_PARAMETERS, 'recorder')
        return SetParametersResult(successful=reason is None, reason=reason or '')

    def close(self, reason: str) -> None:
        """Close the run in progress so that a clean shutdown keeps it."""
        try:
            result = self._session.close_if_recording(reason)
        except DiskFullError as err:
            self._exit_on_full_disk(err)
        if result is not None:
            self.get_logger().info(f'closed {result.run_id} on {reason}')


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    try:
        node = RecorderNode()
    except start_up_parameter_errors() as err:
        rclpy.try_shutdown()
        raise bad_start_parameter('recorder', err) from None
    # The EventsExecutor takes ~20k msg/s against ~4k for the default one (PLATFORM_NOTES).
    # Its spin() (and spin_once() without a timeout) holds the GIL in a busy loop in this
    # Jazzy wheel and never runs callbacks; timed slices work (foothold_msgs_py.event_spin).
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        spin_events(executor, SPIN_TIMEOUT_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.close('shutdown')
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
