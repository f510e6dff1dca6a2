"""The simulator's wait for the scorer service: a blocking scorer function for the selector.

`ScorerWait.__call__` is a `foothold_selection.Scorer`. It is called from inside the gait,
i.e. inside `SimWorld.step`, so while it waits no physics step runs and simulated time does
not advance: results do not depend on how fast the scorer answers. It owns a private node
and executor, so waiting serves only the scorer's response (never cmd_vel or reset_robot in
the middle of a physics step). Every wait is measured (wall seconds) in `waits_s`.
"""

from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import Point
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from foothold_msgs.srv import ScoreFootholds
from foothold_sim.foothold_selection import SwingState

SERVICE_WAIT_S = 10.0  # at start: the scorer node loads its models
ANSWER_TIMEOUT_S = 5.0  # per request: a dead scorer falls back to the nominal foothold


class ScorerUnavailable(RuntimeError):
    """The scorer service did not answer (the selector keeps the nominal foothold)."""


class ScorerWait:
    """Call ScoreFootholds and block until the answer; counts and times every wait."""

    def __init__(
        self,
        service: str,
        context: Context | None = None,
        answer_timeout_s: float = ANSWER_TIMEOUT_S,
    ) -> None:
        """Create the private client node (named after the simulator) and its executor."""
        self.node = Node('simulator_foothold_client', context=context)
        self.client = self.node.create_client(ScoreFootholds, service)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.service = service
        self.answer_timeout_s = answer_timeout_s
        self.waits_s: list[float] = []
        self.failures = 0

    def wait_for_service(self, timeout_s: float = SERVICE_WAIT_S) -> bool:
        """True when the scorer service is there."""
        return self.client.wait_for_service(timeout_sec=timeout_s)

    def __call__(
        self,
        foot_id: str,
        heading_rad: float,
        xy: np.ndarray,
        state: SwingState | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Predicted slip and validity of each candidate, from the scorer node; the robot
        state travels with the request when the gait gave one (a patch model ignores it)."""
        request = ScoreFootholds.Request(foot_id=foot_id, heading=float(heading_rad))
        request.candidates = [Point(x=float(x), y=float(y), z=0.0) for x, y in xy]
        if state is not None:
            request.has_state = True
            request.body_orientation_xyzw = [float(v) for v in state.body_quaternion_xyzw]
            request.feet_position_m = [float(v) for v in np.ravel(state.feet_xyz)]
        started = time.perf_counter()
        future = self.client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=self.answer_timeout_s)
        self.waits_s.append(time.perf_counter() - started)
        if not future.done():
            self.client.remove_pending_request(future)
            self.failures += 1
            raise ScorerUnavailable(
                f'{self.service} did not answer within {self.answer_timeout_s} s'
            )
        response = future.result()
        if not response.success:
            self.failures += 1
            raise ScorerUnavailable(f'{self.service} refused: {response.message}')
        return (
            np.asarray(response.predicted_slip_m, dtype=np.float64),
            np.asarray(response.valid, dtype=bool),
        )

    def summary(self) -> str:
        """Median and worst wait so far, for the log."""
        if not self.waits_s:
            return 'no scorer calls yet'
        waits = np.asarray(self.waits_s) * 1e3
        return (
            f'{len(waits)} scorer calls, wait median {np.median(waits):.1f} ms, '
            f'max {waits.max():.1f} ms, {self.failures} failed'
        )

    def close(self) -> None:
        """Destroy the private node."""
        self.executor.remove_node(self.node)
        self.node.destroy_node()
