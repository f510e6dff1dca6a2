"""The scene a viewer shows, made from the state stream: the topics Foxglove and RViz render.

`ViewerScene` takes each state of a run (and the run's RunRecorder, for its footholds) and
hands (topic, CDR bytes, log time) to a sink: the run's bag, or the live view's server.

- /tf: world -> base from the body pose, then every URDF joint (robot_state_publisher's
  transforms), so each foot link chains to world; without a URDF, base -> <foot>_FOOT from
  the ball centres. Decimated to `tf_period_s` of sim time; /joint_states with it.
- /robot_description: the URDF, once (transient local in the bag's QoS metadata).
- /footholds: one sphere per foothold at its touchdown contact point, id = foothold index;
  recoloured at lift-off by its slip (the dataset's default label: ball centre, else contact).
- /terrain: a PointCloud2 window of the terrain heights around the robot, refreshed when the
  base has moved `cloud_refresh_m` from the last window's centre.
- /foothold_scores: the scorer's OccupancyGrid, passed through as it was published.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from foothold_msgs_py.quadruped_state_cdr import StateView, decode_quadruped_state
from foothold_msgs_py.slip_label import HEAVY_SLIP_BOUNDARY_M, stance_slip_m
from foothold_recorder.recording import Foothold, RunRecorder
from foothold_recorder.urdf_tree import UrdfTree, rotate
from foothold_recorder.viewer_messages import (
    FOOTHOLDS_TOPIC,
    JOINT_STATES_TOPIC,
    ROBOT_DESCRIPTION_TOPIC,
    SCORES_TOPIC,
    TERRAIN_TOPIC,
    TF_TOPIC,
    WORLD_FRAME,
    foothold_marker_layout,
    joint_state_layout,
    point_cloud_cdr,
    robot_description_cdr,
    tf_layout,
)

Sink = Callable[[str, bytes, int], None]  # topic, CDR bytes, log time (ns of sim time)
BASE_FRAME = 'base'


# The recorder's bags: /tf and /joint_states at 10 Hz of sim time, their values rounded to
# float32 (the recording's precision, foothold_recorder.precision). A 0.3 s swing still shows
# in 3 poses; at 50 Hz and float64 these two topics cost about 20 kB per foothold, at 10 Hz
# and float32 2.5 kB (docs/recording_format.md). The live view keeps 50 Hz and float64.
BAG_TF_PERIOD_S = 0.1


@dataclass(frozen=True)
class ViewerConfig:
    """Rates and sizes of the viewer topics (sim time, metres)."""

    tf_period_s: float = 0.02  # /tf and /joint_states at 50 Hz of sim time (states: 100 Hz)
    cloud_half_size_m: float = 0.8  # the terrain window is 1.6 m square around the base
    cloud_stride_px: int = 2  # every 2nd terrain pixel: 2 cm on the thesis's 1 cm terrains
    cloud_refresh_m: float = 0.3  # a new window once the base is this far from the last
    marker_diameter_m: float = 0.04  # the ball foot is 5 cm
    heavy_slip_m: float = HEAVY_SLIP_BOUNDARY_M  # red from here on
    float32_values: bool = False  # /tf and /joint_states values rounded to float32


# RGBA of the foothold spheres: grey until lift-off, then green (no slip) to yellow (the
# heavy-slip boundary) and red for a heavy slip (slip > boundary, thesis 4.1).
UNKNOWN_RGBA = (0.6, 0.6, 0.6, 0.9)
HEAVY_RGBA = (0.9, 0.1, 0.1, 1.0)


def slip_rgba(slip_m: float, heavy_slip_m: float = HEAVY_SLIP_BOUNDARY_M) -> tuple[float, ...]:
    """The colour of a foothold of slip `slip_m` (NaN: unknown, grey)."""
    if not math.isfinite(slip_m):
        return UNKNOWN_RGBA
    if slip_m > heavy_slip_m:
        return HEAVY_RGBA
    level = min(1.0, slip_m / heavy_slip_m)  # 0 green .. 1 yellow
    return (level, 0.8, 0.1, 1.0)


def foothold_slip_m(foothold: Foothold) -> float:
    """The display slip: of the ball centre where recorded, else of the contact point."""
    positions = foothold.foot_centre if foothold.foot_centre is not None else None
    return stance_slip_m(
        foothold.force_profile,
        positions if positions is not None else foothold.foot_position,
    )


class TerrainWindow:
    """Point clouds of a height image around a point (terrain heights are world z)."""

    def __init__(self, terrain: Any, config: ViewerConfig) -> None:
        """`terrain`: a foothold_sim.terrain.Terrain (heights_m, world_to_pixel)."""
        self.terrain = terrain
        self.stride = max(1, int(config.cloud_stride_px))
        self.half_px = max(1, round(config.cloud_half_size_m / terrain.resolution_m))

    def points(self, x_m: float, y_m: float) -> np.ndarray:
        """(N, 3) float32 points of the window centred on (x, y), on a grid fixed to the
        terrain (every `stride`-th pixel), so windows overlap exactly where they meet."""
        rows_n, cols_n = self.terrain.shape_px
        row, col = self.terrain.world_to_pixel(x_m, y_m)
        s = self.stride
        r_lo = max(0, int(row) - self.half_px) // s * s
        c_lo = max(0, int(col) - self.half_px) // s * s
        rows = np.arange(r_lo, min(rows_n, int(row) + self.half_px + 1), s)
        cols = np.arange(c_lo, min(cols_n, int(col) + self.half_px + 1), s)
        if rows.size == 0 or cols.size == 0:
            return np.zeros((0, 3), dtype=np.float32)
        grid_r, grid_c = np.meshgrid(rows, cols, indexing='ij')
        x, y = self.terrain.pixel_to_world(grid_r, grid_c)
        z = self.terrain.heights_m[grid_r, grid_c]
        return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1).astype(np.float32)


class ViewerScene:
    """The viewer topics of one stream of states, handed to `sink` as CDR bytes."""

    def __init__(
        self,
        sink: Sink,
        config: ViewerConfig | None = None,
        terrain: TerrainWindow | None = None,
        marker_id_offset: int = 0,
    ) -> None:
        """`marker_id_offset` is added to the foothold index of each marker id."""
        self.sink = sink
        self.marker_id_offset = marker_id_offset
        self.config = config or ViewerConfig()
        self.terrain = terrain
        self._tree: UrdfTree | None = None
        self._description: str | None = None
        self._description_written = False
        self._tf_period_ns = round(self.config.tf_period_s * 1e9)
        self._next_tf_ns: int | None = None
        self._tf = None  # (layout, joint names) for the frames of the current description
        self._joints = None  # (layout, joint names) of the last state's joints
        self._marker = foothold_marker_layout(self.config.marker_diameter_m)
        self._cloud_centre: tuple[float, float] | None = None
        self._marked = 0  # footholds started that have a marker
        self._recoloured = 0  # footholds completed that were recoloured
        self._pending_grid: bytes | None = None
        self.counts: dict[str, int] = {}

    @property
    def robot_description(self) -> str | None:
        """The URDF in use, if any."""
        return self._description

    # -- inputs -------------------------------------------------------------------------------

    def set_robot_description(self, urdf_text: str) -> None:
        """Use this URDF for /tf and write it (again only if it changed)."""
        if urdf_text == self._description:
            return
        self._tree = UrdfTree(urdf_text)  # RobotDescriptionError: the old one stays in use
        self._description = urdf_text
        self._description_written = False
        self._tf = None

    def set_scores(self, grid_cdr: bytes) -> None:
        """The scorer's latest OccupancyGrid (CDR); written with the next state."""
        self._pending_grid = grid_cdr

    def on_state(
        self, data: bytes, stamp_ns: int, recorder: RunRecorder | None = None, **decode: Any
    ) -> None:
        """One state of the stream (serialized QuadrupedState, its stamp); `recorder`: the
        run's RunRecorder after it took this state (footholds come from it). `decode`:
        options of decode_quadruped_state (with_foot_position for old bags)."""
        if self._description is not None and not self._description_written:
            self._emit(ROBOT_DESCRIPTION_TOPIC, robot_description_cdr(self._description), stamp_ns)
            self._description_written = True
        if self._pending_grid is not None:
            self._emit(SCORES_TOPIC, self._pending_grid, stamp_ns)
            self._pending_grid = None
        if recorder is not None:
            self._footholds(recorder, stamp_ns)
        # On a fixed grid of sim-time periods (stamps rounded to the ns may fall a hair short).
        period = self._tf_period_ns
        late_ns = stamp_ns + period // 10
        if self._next_tf_ns is not None and late_ns < self._next_tf_ns:
            return
        self._next_tf_ns = (late_ns // period + 1) * period
        state = decode_quadruped_state(data, **decode)
        self._transforms(state, stamp_ns)
        self._cloud(state, stamp_ns)

    # -- outputs ------------------------------------------------------------------------------

    def _emit(self, topic: str, data: bytes, stamp_ns: int) -> None:
        self.sink(topic, data, stamp_ns)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def _transforms(self, state: StateView, stamp_ns: int) -> None:
        sec, nanosec = state.stamp_sec, state.stamp_nanosec
        positions = dict(zip(state.joint_names, state.joint_positions))
        values: list[Any] = [sec, nanosec, *state.position, *state.orientation]
        if self._tree is not None:
            for translation, rotation in self._tree.poses(positions):
                values += (sec, nanosec, *translation, *rotation)
            edges = self._tree.edges
            root = self._tree.root_link
        else:  # no URDF yet: the ball centres, in the base frame
            inverse = (*(-c for c in state.orientation[:3]), state.orientation[3])
            edges = ()
            for foot in state.feet:
                offset = tuple(f - b for f, b in zip(foot.foot_position, state.position))
                local = rotate(inverse, offset)  # type: ignore[arg-type]
                edges += ((BASE_FRAME, f'{foot.foot_id}_FOOT'),)
                values += (sec, nanosec, *local, 0.0, 0.0, 0.0, 1.0)
            root = BASE_FRAME
        edges = ((WORLD_FRAME, root), *edges)
        if self._tf is None or self._tf[1] != edges:
            self._tf = (tf_layout(edges), edges)
        if self.config.float32_values:
            values = _float32(values)
        self._emit(TF_TOPIC, self._tf[0].pack(values), stamp_ns)
        shape = (
            state.joint_names,
            (len(state.joint_positions), len(state.joint_velocities), len(state.joint_efforts)),
        )
        if self._joints is None or self._joints[1] != shape:
            self._joints = (joint_state_layout(*shape), shape)
        joints = [
            sec, nanosec, *state.joint_positions, *state.joint_velocities, *state.joint_efforts
        ]  # fmt: skip
        if self.config.float32_values:
            joints = _float32(joints)
        self._emit(JOINT_STATES_TOPIC, self._joints[0].pack(joints), stamp_ns)

    def _cloud(self, state: StateView, stamp_ns: int) -> None:
        if self.terrain is None:
            return
        x, y = state.position[0], state.position[1]
        centre = self._cloud_centre
        if centre is not None and math.hypot(x - centre[0], y - centre[1]) < (
            self.config.cloud_refresh_m
        ):
            return
        self._cloud_centre = (x, y)
        points = self.terrain.points(x, y)
        self._emit(
            TERRAIN_TOPIC, point_cloud_cdr(state.stamp_sec, state.stamp_nanosec, points), stamp_ns
        )

    def _footholds(self, recorder: RunRecorder, stamp_ns: int) -> None:
        if recorder.footholds_started > self._marked:
            for index, position in sorted(recorder.open_stances().values()):
                if index >= self._marked:
                    self._mark(index, position, UNKNOWN_RGBA, stamp_ns)
            self._marked = recorder.footholds_started
        if recorder.footholds_completed > self._recoloured:
            for foothold in recorder.completed_since(self._recoloured):
                rgba = slip_rgba(foothold_slip_m(foothold), self.config.heavy_slip_m)
                self._mark(foothold.index, tuple(foothold.foot_position[0]), rgba, stamp_ns)
            self._recoloured = recorder.footholds_completed

    def _mark(self, index: int, position: tuple, rgba: tuple, stamp_ns: int) -> None:
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        self._emit(
            FOOTHOLDS_TOPIC,
            self._marker.pack(
                (sec, nanosec, index + self.marker_id_offset, *map(float, position), *rgba)
            ),
            stamp_ns,
        )


def _float32(values: list[Any]) -> list[Any]:
    """The float values rounded to float32 (stamps, which are ints, as they are): a float32
    double ends in 29 zero bits, which the bag's zstd chunks then store almost for free."""
    floats = [i for i, v in enumerate(values) if not isinstance(v, int)]
    rounded = np.asarray([values[i] for i in floats], dtype=np.float64).astype(np.float32)
    out = list(values)
    for i, v in zip(floats, rounded.tolist()):
        out[i] = v
    return out
