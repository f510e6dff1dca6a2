"""The plain-Python side of the scorer node: check a request, score it, grid the answer.

`ScoreHandler.handle` never raises on a bad request: it answers success false with the reason
(empty list, NaN heading, unknown foot, too many candidates, a robot state with NaN or a zero
quaternion, no state for a model that reads it), so the node lives. A patch-only model
ignores the state (docs/closed_loop.md, service version SERVICE_VERSION).
`occupancy_window` turns the last scored candidates into an OccupancyGrid-like cell array:
slip 0 -> 0, slip >= `full_scale_m` -> 100, linear between; -1 = not scored or invalid.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from foothold_learning.closed_loop.foothold_scorers import FOOT_IDS, PatchScorer
from foothold_learning.models.model_inputs import INPUTS_STATE
from foothold_sim.foothold_selection import SwingState

SERVICE_VERSION = 2  # 1: foot, heading, candidates; 2: + the robot state (has_state, ...)
MIN_QUATERNION_NORM = 0.5  # a unit quaternion sent in float64 is 1; zeros mean none was set

MAX_CANDIDATES = 10_000  # a request beyond this is a bug in the caller, not a foothold plan
OCCUPANCY_FULL_SCALE_M = 0.04  # 100 % = 4 cm of predicted slip: twice the heavy-slip label
OCCUPANCY_UNKNOWN = -1
# A window is one cell per candidate spacing around the scored candidates; a request with
# candidates kilometres apart would need billions of cells (and once killed the node).
MAX_GRID_CELLS = 4_000_000  # 40 m x 40 m at 2 cm


@dataclass
class ScoreAnswer:
    """What the service responds."""

    slip_m: np.ndarray
    valid: np.ndarray
    model: str
    success: bool
    message: str
    elapsed_s: float = 0.0
    used_state: bool = False  # the model read the request's robot state


@dataclass
class GridWindow:
    """Cells (row-major, rows along +y) of a square window in the world frame."""

    origin_xy_m: tuple[float, float]  # centre of cell (0, 0) minus half a cell
    resolution_m: float
    width: int
    height: int
    data: list[int]


class ScoreHandler:
    """Validate and score ScoreFootholds requests with one scorer."""

    def __init__(self, scorer: PatchScorer) -> None:
        """Keep the scorer; remember the last scored window for the grid publisher."""
        self.scorer = scorer
        self.last_xy: np.ndarray | None = None
        self.last_slip: np.ndarray | None = None
        self.last_valid: np.ndarray | None = None

    def _refusal(self, foot_id: str, heading_rad: float, n: int) -> str:
        """Why a request cannot be scored, or '' when it can."""
        if foot_id not in FOOT_IDS:
            return f'unknown foot_id {foot_id!r}; use one of {", ".join(FOOT_IDS)}'
        if not math.isfinite(heading_rad):
            return f'heading {heading_rad} is not finite; give the walking direction in rad'
        if n == 0:
            return 'no candidates; send at least one foot-centre point'
        if n > MAX_CANDIDATES:
            return f'{n} candidates is more than {MAX_CANDIDATES}; split the request'
        return ''

    def _state_refusal(self, state: SwingState | None) -> str:
        """Why the robot state of a request cannot be used, or '' when it can."""
        if state is None:
            if getattr(self.scorer, 'needs_state', False):
                return (
                    f'the {self.scorer.name} model reads the robot state (--inputs '
                    f'{INPUTS_STATE}); send has_state true with body_orientation_xyzw and '
                    'feet_position_m'
                )
            return ''
        quaternion = np.asarray(state.body_quaternion_xyzw, dtype=np.float64)
        feet = np.asarray(state.feet_xyz, dtype=np.float64)
        if quaternion.shape != (4,) or feet.shape != (4, 3):
            return (
                f'the state needs 4 orientation values and 4 x 3 foot positions, got '
                f'{quaternion.size} and {feet.size}'
            )
        if not (np.isfinite(quaternion).all() and np.isfinite(feet).all()):
            return 'the robot state has NaN or infinite values; send the measured state'
        if np.linalg.norm(quaternion) < MIN_QUATERNION_NORM:
            return (
                f'body_orientation_xyzw {quaternion.tolist()} is not a rotation; send the '
                'trunk orientation as a unit quaternion x y z w'
            )
        return ''

    def handle(
        self,
        foot_id: str,
        heading_rad: float,
        points: np.ndarray,
        state: SwingState | None = None,
    ) -> ScoreAnswer:
        """Score (N, 2+) world points for a foot and heading; refusals are answers too.

        `state` is the robot at the swing (None: the request carries none).
        """
        started = time.perf_counter()
        points = np.asarray(points, dtype=np.float64)
        points = points.reshape(len(points), -1) if points.size else np.zeros((0, 3))
        reason = self._refusal(foot_id, float(heading_rad), len(points))
        reason = reason or self._state_refusal(state)
        if reason:
            return ScoreAnswer(np.zeros(0), np.zeros(0, bool), self.scorer.name, False, reason)
        if state is not None:
            q = np.asarray(state.body_quaternion_xyzw, dtype=np.float64)
            state = SwingState(q / np.linalg.norm(q), np.asarray(state.feet_xyz, np.float64))
        xy = points[:, :2]
        if getattr(self.scorer, 'needs_state', False):
            slip, valid = self.scorer(foot_id, float(heading_rad), xy, state=state)
        else:  # a patch-only model ignores the state
            slip, valid = self.scorer(foot_id, float(heading_rad), xy)
        self.last_xy, self.last_slip, self.last_valid = xy, slip, valid
        message = f'{int(valid.sum())} of {len(xy)} candidates scored'
        return ScoreAnswer(
            slip,
            valid,
            self.scorer.name,
            True,
            message,
            time.perf_counter() - started,
            used_state=getattr(self.scorer, 'needs_state', False),
        )


def occupancy_values(
    slip_m: np.ndarray, valid: np.ndarray, full_scale_m: float = OCCUPANCY_FULL_SCALE_M
) -> np.ndarray:
    """Slip mapped linearly to 0..100 (clipped), OCCUPANCY_UNKNOWN where not valid."""
    values = np.clip(np.rint(100.0 * np.nan_to_num(slip_m) / full_scale_m), 0, 100)
    return np.where(valid, values, OCCUPANCY_UNKNOWN).astype(np.int8)


def occupancy_window(
    xy: np.ndarray,
    slip_m: np.ndarray,
    valid: np.ndarray,
    resolution_m: float,
    full_scale_m: float = OCCUPANCY_FULL_SCALE_M,
) -> GridWindow:
    """The bounding window of the valid (scored, on-map) points at `resolution_m`, one cell
    per point; an empty window (0 x 0) if it would exceed MAX_GRID_CELLS."""
    keep = np.isfinite(xy).all(axis=1) & np.asarray(valid, dtype=bool)
    xy, slip_m, valid = xy[keep], slip_m[keep], valid[keep]
    empty = GridWindow((0.0, 0.0), resolution_m, 0, 0, [])
    if len(xy) == 0:
        return empty
    low = xy.min(axis=0) - 0.5 * resolution_m
    span = np.floor((xy.max(axis=0) - low) / resolution_m) + 1
    if not np.isfinite(span).all() or float(np.prod(span)) > MAX_GRID_CELLS:
        return empty
    cells = np.floor((xy - low) / resolution_m).astype(int)
    width, height = (int(v) + 1 for v in cells.max(axis=0))
    grid = np.full((height, width), OCCUPANCY_UNKNOWN, dtype=np.int8)
    grid[cells[:, 1], cells[:, 0]] = occupancy_values(slip_m, valid, full_scale_m)
    return GridWindow(
        (float(low[0]), float(low[1])), resolution_m, width, height, grid.ravel().tolist()
    )
