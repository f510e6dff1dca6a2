"""The ground under the robot: a window of the terrain image as a PyBullet heightfield.

Why a window (measured, docs/simulator.md): a full 2049 x 2049 heightfield takes ~20 s and
~3.9 GB to build, and in-memory heightfields above 1448 x 1448 are silently truncated, while
stepping cost does not depend on the grid size. A 257 x 257 window (2.56 m square, 1 cm
cells, exactly the terrain pixels) builds in ~0.2 s and is re-centred on the robot in ~30 ms
by replacing its heights in place and moving the body by a whole number of pixels, so the
triangles under the feet stay exactly where they were.

Two facts of PyBullet's heightfield shape shape the code:
- the body is centred vertically on (min + max) / 2 of the heights it was created with, and
  replacing the heights keeps that centre (and the collision bounds). Every window therefore
  has its first pixel set to the terrain minimum and its last pixel to the terrain maximum
  (two far corners, never under a foot), so all windows share one vertical centre;
- the data row index runs along y and the column index along x, like the terrain image
  (numHeightfieldRows is the number of columns): `heights[r0:r1, c0:c1].ravel()` is right.
"""

from __future__ import annotations

import numpy as np

from foothold_sim.errors import SimulationError
from foothold_sim.quiet_pybullet import pybullet
from foothold_sim.terrain import Terrain

GROUND_RAY_GROUP = 0x2  # collision group bit carried only by the ground


class HeightfieldWindow:
    """A square heightfield showing terrain pixels around a centre, movable in whole pixels."""

    def __init__(
        self, client: int, terrain: Terrain, size_px: int, recentre_margin_m: float
    ) -> None:
        """Create the heightfield body around the terrain centre."""
        self.client = client
        self.terrain = terrain
        rows, cols = terrain.shape_px
        self.rows = min(size_px, rows)
        self.cols = min(size_px, cols)
        self.recentre_margin_m = recentre_margin_m
        self.pin_low_m = float(terrain.heights_m.min())
        self.pin_high_m = float(terrain.heights_m.max())
        self.moves = 0
        self.r0, self.c0 = self._window_origin(0.0, 0.0)
        data = self._window_data(self.r0, self.c0)
        res = terrain.resolution_m
        self.shape_id = pybullet.createCollisionShape(
            pybullet.GEOM_HEIGHTFIELD,
            meshScale=[res, res, 1.0],
            heightfieldData=data,
            numHeightfieldRows=self.cols,
            numHeightfieldColumns=self.rows,
            physicsClientId=client,
        )
        if self.shape_id < 0:
            raise SimulationError('PyBullet refused to create the terrain heightfield shape')
        self.body_id = pybullet.createMultiBody(
            0, self.shape_id, basePosition=self._body_position(), physicsClientId=client
        )
        # An extra collision group bit lets rays see only the ground (ray_heights).
        pybullet.setCollisionFilterGroupMask(
            self.body_id, -1, 1 | GROUND_RAY_GROUP, -1, physicsClientId=client
        )

    def _window_origin(self, x_m: float, y_m: float) -> tuple[int, int]:
        """First (row, col) of the window centred as near as possible on (x, y)."""
        rows, cols = self.terrain.shape_px
        row, col = self.terrain.world_to_pixel(x_m, y_m)
        r0 = round(float(row)) - (self.rows - 1) // 2
        c0 = round(float(col)) - (self.cols - 1) // 2
        return int(np.clip(r0, 0, rows - self.rows)), int(np.clip(c0, 0, cols - self.cols))

    def _window_data(self, r0: int, c0: int) -> np.ndarray:
        """Flattened heights of the window, with the two pinned corner pixels."""
        window = np.array(
            self.terrain.heights_m[r0 : r0 + self.rows, c0 : c0 + self.cols], dtype=np.float32
        )
        window[0, 0] = self.pin_low_m
        window[-1, -1] = self.pin_high_m
        return window.ravel()

    def _body_position(self) -> list[float]:
        """World position of the heightfield body for the current window."""
        x, y = self.terrain.pixel_to_world(
            self.r0 + (self.rows - 1) / 2.0, self.c0 + (self.cols - 1) / 2.0
        )
        return [float(x), float(y), 0.5 * (self.pin_low_m + self.pin_high_m)]

    @property
    def centre_m(self) -> tuple[float, float]:
        """World (x, y) of the window centre."""
        x, y, _ = self._body_position()
        return x, y

    def covers(self, x_m: float, y_m: float, margin_m: float) -> bool:
        """True when (x, y) is at least `margin_m` inside the window (or the terrain edge)."""
        rows, cols = self.terrain.shape_px
        row, col = self.terrain.world_to_pixel(x_m, y_m)
        m = margin_m / self.terrain.resolution_m
        ok_r = (self.r0 == 0 or row >= self.r0 + m) and (
            self.r0 + self.rows == rows or row <= self.r0 + self.rows - 1 - m
        )
        ok_c = (self.c0 == 0 or col >= self.c0 + m) and (
            self.c0 + self.cols == cols or col <= self.c0 + self.cols - 1 - m
        )
        return bool(ok_r and ok_c)

    def follow(self, x_m: float, y_m: float) -> bool:
        """Re-centre on (x, y) when it came within the margin of the window edge."""
        if self.covers(x_m, y_m, self.recentre_margin_m):
            return False
        return self.move_to(x_m, y_m)

    def move_to(self, x_m: float, y_m: float) -> bool:
        """Show the terrain around (x, y): replace the heights, move the body; True if moved."""
        r0, c0 = self._window_origin(x_m, y_m)
        if (r0, c0) == (self.r0, self.c0):
            return False
        self.r0, self.c0 = r0, c0
        res = self.terrain.resolution_m
        pybullet.createCollisionShape(
            pybullet.GEOM_HEIGHTFIELD,
            meshScale=[res, res, 1.0],
            heightfieldData=self._window_data(r0, c0),
            numHeightfieldRows=self.cols,
            numHeightfieldColumns=self.rows,
            replaceHeightfieldIndex=self.shape_id,
            physicsClientId=self.client,
        )
        pybullet.resetBasePositionAndOrientation(
            self.body_id, self._body_position(), [0.0, 0.0, 0.0, 1.0], physicsClientId=self.client
        )
        self.moves += 1
        return True

    def ray_heights(self, xy_m: np.ndarray) -> np.ndarray:
        """Heights where vertical rays at points (n, 2) hit this ground (NaN for a miss)."""
        top = self.pin_high_m + 1.0
        bottom = self.pin_low_m - 1.0
        starts = [[float(x), float(y), top] for x, y in xy_m]
        ends = [[float(x), float(y), bottom] for x, y in xy_m]
        out = np.full(len(starts), np.nan)
        batch = pybullet.MAX_RAY_INTERSECTION_BATCH_SIZE - 1
        for i in range(0, len(starts), batch):
            hits = pybullet.rayTestBatch(
                starts[i : i + batch],
                ends[i : i + batch],
                collisionFilterMask=GROUND_RAY_GROUP,
                physicsClientId=self.client,
            )
            for j, hit in enumerate(hits):
                if hit[0] == self.body_id:
                    out[i + j] = hit[3][2]
        return out


class PlaneGround:
    """An infinite plane at the height of a flat terrain: the speed baseline of the benches."""

    def __init__(self, client: int, terrain: Terrain) -> None:
        """Create the plane; refuse terrains that are not flat."""
        low, high = float(terrain.heights_m.min()), float(terrain.heights_m.max())
        if high - low > 1e-9:
            raise SimulationError(
                f'a plane ground needs a flat terrain, but {terrain.terrain_id} spans '
                f'{low:.4f}..{high:.4f} m; use the heightfield ground'
            )
        self.client = client
        self.terrain = terrain
        self.height_m = low
        self.moves = 0
        shape = pybullet.createCollisionShape(pybullet.GEOM_PLANE, physicsClientId=client)
        self.body_id = pybullet.createMultiBody(
            0, shape, basePosition=[0.0, 0.0, low], physicsClientId=client
        )
        pybullet.setCollisionFilterGroupMask(
            self.body_id, -1, 1 | GROUND_RAY_GROUP, -1, physicsClientId=client
        )

    @property
    def centre_m(self) -> tuple[float, float]:
        """The plane has no window: its centre is the origin."""
        return 0.0, 0.0

    def follow(self, x_m: float, y_m: float) -> bool:
        """Nothing to follow."""
        return False

    def move_to(self, x_m: float, y_m: float) -> bool:
        """Nothing to move."""
        return False

    def ray_heights(self, xy_m: np.ndarray) -> np.ndarray:
        """The plane height everywhere."""
        return np.full(len(xy_m), self.height_m)
