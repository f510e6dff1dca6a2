"""Scorer node: serves ScoreFootholds and shows the last scored window as an OccupancyGrid.

Thin adapter around `foothold_learning.closed_loop.score_service.ScoreHandler`.
The heights come from `terrain_file` through `TerrainHeightSource`; an elevation-map subscriber
would implement the same two-method `HeightSource` and replace it.
"""

from __future__ import annotations

import numpy as np
import rclpy
from geometry_msgs.msg import Pose
from nav_msgs.msg import OccupancyGrid
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile

from foothold_learning.closed_loop.foothold_scorers import (
    MODEL_NAMES,
    TerrainHeightSource,
    make_scorer,
)
from foothold_learning.closed_loop.score_service import (
    OCCUPANCY_FULL_SCALE_M,
    SERVICE_VERSION,
    ScoreHandler,
    occupancy_window,
)
from foothold_learning.errors import FootholdLearningError
from foothold_msgs.srv import ScoreFootholds
from foothold_msgs_py.input_checks import (
    RejectionLog,
    bad_start_parameter,
    start_only_problem,
    start_up_parameter_errors,
)
from foothold_sim.errors import FootholdSimError
from foothold_sim.foothold_selection import SwingState
from foothold_sim.terrain import load_terrain

START_ONLY_PARAMETERS = frozenset(
    {'terrain_file', 'model', 'models', 'grid_rate_hz', 'grid_resolution_m', 'grid_full_scale_m'}
)
GRID_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)  # late viewers
WORLD_FRAME = 'world'


def _descriptor(
    description: str, low: float | None = None, high: float | None = None
) -> ParameterDescriptor:
    ranges = [] if low is None else [FloatingPointRange(from_value=low, to_value=high)]
    return ParameterDescriptor(description=description, floating_point_range=ranges)


class ScorerNode(Node):
    """Parameters in, ScoreFootholds served, OccupancyGrid out (rate-limited timer)."""

    def __init__(self) -> None:
        super().__init__('scorer')
        self.declare_parameter(
            'terrain_file',
            '',
            _descriptor('Terrain <id>.png/.json the robot walks on (the height source).'),
        )
        self.declare_parameter(
            'model', 'heuristic', _descriptor(f'Scorer: one of {", ".join(MODEL_NAMES)}.')
        )
        self.declare_parameter(
            'models',
            '',
            _descriptor(
                'Folder written by `foothold train`, or reference[:patch|state|failure] for '
                'the shipped reference models (needed for svr and cnn).'
            ),
        )
        self.declare_parameter(
            'grid_rate_hz',
            2.0,
            _descriptor(
                'Most OccupancyGrid messages per second of the node clock, Hz.', 0.1, 50.0
            ),
        )
        self.declare_parameter(
            'grid_resolution_m',
            0.02,
            _descriptor(
                'Cell size of the published window (the candidate spacing), m.', 0.001, 1.0
            ),
        )
        self.declare_parameter(
            'grid_full_scale_m',
            OCCUPANCY_FULL_SCALE_M,
            _descriptor(
                'Predicted slip shown as 100 in the grid (0 = no slip, linear), m.', 0.001, 1.0
            ),
        )
        param = lambda name: self.get_parameter(name).value  # noqa: E731
        terrain_file, model = param('terrain_file'), param('model')
        if not terrain_file:
            raise SystemExit(
                'scorer: parameter terrain_file is required '
                '(--ros-args -p terrain_file:=terrains/terrain_000.png)'
            )
        try:
            terrain = load_terrain(terrain_file)
            scorer = make_scorer(model, TerrainHeightSource(terrain), param('models') or None)
        except (FootholdLearningError, FootholdSimError, OSError) as err:
            raise SystemExit(f'scorer: {err}') from err
        self._handler = ScoreHandler(scorer)
        self._resolution_m = float(param('grid_resolution_m'))
        self._full_scale_m = float(param('grid_full_scale_m'))
        self._grid_dirty = False
        self.requests = 0
        self._rejections = RejectionLog(self.get_logger().warning)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._grid_pub = self.create_publisher(OccupancyGrid, 'foothold_scores', GRID_QOS)
        self.create_service(ScoreFootholds, 'score_footholds', self._score)
        self.create_timer(1.0 / float(param('grid_rate_hz')), self._publish_grid)
        self.get_logger().info(f'scoring with {model} on terrain {terrain.terrain_id}')

    def _score(
        self, request: ScoreFootholds.Request, response: ScoreFootholds.Response
    ) -> ScoreFootholds.Response:
        points = np.array([(p.x, p.y, p.z) for p in request.candidates], dtype=np.float64)
        state = None
        if request.has_state:
            state = SwingState(
                np.asarray(request.body_orientation_xyzw, dtype=np.float64),
                np.asarray(request.feet_position_m, dtype=np.float64).reshape(4, 3),
            )
        answer = self._handler.handle(request.foot_id, request.heading, points, state)
        self.requests += 1
        if self.requests == 1:
            self.get_logger().info(
                f'first request answered in {answer.elapsed_s * 1e3:.1f} ms: {answer.message}'
            )
        response.predicted_slip_m = answer.slip_m.tolist()
        response.valid = answer.valid.tolist()
        response.model = answer.model
        response.success, response.message = answer.success, answer.message
        response.version = SERVICE_VERSION
        response.used_state = bool(answer.success and answer.used_state)
        if not answer.success:
            self._rejections.reject('score_request_refused', answer.message)
        self._grid_dirty = self._grid_dirty or answer.success
        return response

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        """Every parameter is read at start: refuse a change instead of ignoring it."""
        reason = start_only_problem(parameters, START_ONLY_PARAMETERS, 'scorer')
        return SetParametersResult(successful=reason is None, reason=reason or '')

    def _publish_grid(self) -> None:
        if not self._grid_dirty or self._handler.last_xy is None:
            return
        self._grid_dirty = False
        h = self._handler
        window = occupancy_window(
            h.last_xy, h.last_slip, h.last_valid, self._resolution_m, self._full_scale_m
        )
        if window.width == 0:  # nothing on the map to show, or too wide a window
            self._rejections.reject('grid_window_empty', 'no scored candidate fits a grid')
            return
        msg = OccupancyGrid()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = WORLD_FRAME
        msg.info.resolution = window.resolution_m
        msg.info.width, msg.info.height = window.width, window.height
        msg.info.origin = Pose()
        msg.info.origin.position.x, msg.info.origin.position.y = window.origin_xy_m
        msg.info.origin.orientation.w = 1.0
        msg.data = window.data
        self._grid_pub.publish(msg)


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = ScorerNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except start_up_parameter_errors() as err:
        raise bad_start_parameter('scorer', err) from None
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
