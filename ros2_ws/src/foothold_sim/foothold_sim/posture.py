"""Slope-aware trunk posture of the crawl (GaitConfig.posture = 'slope'; docs/closed_loop.md).

The level posture keeps the trunk level at the standing height above the mean of its feet: on a
slope rising by s along the walk, the hind hips end up 0.25 s higher above their feet than the
nominal height (the hips are 0.25 m from the centre), and at 12 deg a downhill leg is straight.
The slope posture instead tilts the trunk so that its x and y axes lie parallel to the plane
fitted through the stance feet, and puts the trunk centre where each hip is the standing
height (vertically) above its own foot, in the least-squares sense over the stance legs. Every
leg then has the length it has on flat ground, whatever the slope.

The footholds stay where they are (under the hips in world xy) and the gait keeps the trunk
centre inside the support triangle in world xy: the support polygon projected along gravity,
which is what static stability needs on a slope (projecting along the terrain normal would put
the centre of mass h sin(slope) downhill of where the gait thinks it is).

Plain floats: `update` runs every gait tick.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

# A fitted plane steeper than this is not a slope the crawl walks (terrains stop at 30 deg,
# foothold_sim.terrain.MAX_SLOPE_DEG); it also keeps the trunk clear of the monitor's 40 deg.
MAX_TILT_DEG = 30.0
# Plane fits of feet closer to collinear than this (m^4, det of the centred xy moments) keep the
# previous tilt: three stance feet of the crawl span about 0.5 m x 0.4 m (det ~ 1e-3 m^4).
MIN_FIT_DET_M4 = 1e-8


def fit_plane(points: Sequence[Sequence[float]]) -> tuple[float, float, float, float] | None:
    """Least-squares plane z = z0 + gx (x - x0) + gy (y - y0) through >= 3 points (x, y, z):
    (x0, y0, gx, gy) with (x0, y0) their xy centroid; None when the xy are nearly collinear."""
    n = len(points)
    if n < 3:
        return None
    x0 = sum(p[0] for p in points) / n
    y0 = sum(p[1] for p in points) / n
    z0 = sum(p[2] for p in points) / n
    sxx = sxy = syy = sxz = syz = 0.0
    for x, y, z in points:
        dx, dy, dz = x - x0, y - y0, z - z0
        sxx += dx * dx
        sxy += dx * dy
        syy += dy * dy
        sxz += dx * dz
        syz += dy * dz
    det = sxx * syy - sxy * sxy
    if not det > MIN_FIT_DET_M4:
        return None
    return x0, y0, (syy * sxz - sxy * syz) / det, (sxx * syz - sxy * sxz) / det


def clip_gradient(gx: float, gy: float, max_tilt_deg: float = MAX_TILT_DEG) -> tuple[float, float]:
    """Gradient (dz/dx, dz/dy) scaled down to a tilt of at most `max_tilt_deg`."""
    limit = math.tan(math.radians(max_tilt_deg))
    norm = math.hypot(gx, gy)
    if norm <= limit:
        return gx, gy
    return gx * limit / norm, gy * limit / norm


def attitude(gx: float, gy: float, yaw_rad: float) -> tuple[float, float]:
    """(roll, pitch) in rad, ZYX Euler (PyBullet's order), of a trunk heading `yaw_rad` whose x
    and y axes lie in a plane of gradient (gx, gy): pitch < 0 is nose up."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    rise_forward = gx * c + gy * s
    rise_left = gy * c - gx * s
    pitch = -math.atan(rise_forward)
    roll = math.atan(rise_left / math.sqrt(1.0 + rise_forward * rise_forward))
    return roll, pitch


def rotation_zyx(roll: float, pitch: float, yaw: float) -> list[list[float]]:
    """Trunk-to-world rotation Rz(yaw) Ry(pitch) Rx(roll) as rows of plain floats."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]


def hip_rise(rotation: list[list[float]], hip: Sequence[float]) -> float:
    """World z of a hip (trunk-frame point) above the trunk centre under `rotation`."""
    row = rotation[2]
    return row[0] * hip[0] + row[1] * hip[1] + row[2] * hip[2]


def centre_height(
    feet: Sequence[Sequence[float]],
    legs: Sequence[int],
    hips: Sequence[Sequence[float]],
    rotation: list[list[float]],
) -> float:
    """Trunk-centre z (minus the standing height) that puts the hips of `legs`, on average, the
    standing height above their own feet: mean of foot z - hip rise."""
    return sum(feet[leg][2] - hip_rise(rotation, hips[leg]) for leg in legs) / len(legs)


class SlopePosture:
    """Low-passed ground plane of the stance feet -> the trunk's tilt and centre height."""

    def __init__(
        self,
        hips: Sequence[Sequence[float]],
        tilt_tau_s: float,
        height_tau_s: float,
        max_tilt_deg: float = MAX_TILT_DEG,
        max_hip_excess_m: float | None = None,
    ) -> None:
        """`hips` (4, 3) in the trunk frame; filter time constants in s. `max_hip_excess_m`
        (None = off): no hip of a fitted leg stands more than this above the standing height
        over its own foot, so the plane fit of uneven feet never stretches a leg beyond reach."""
        self._hips = [list(map(float, hip)) for hip in hips]
        self._max_hip_excess_m = max_hip_excess_m
        self._tilt_tau_s = tilt_tau_s
        self._height_tau_s = height_tau_s
        self._max_tilt_deg = max_tilt_deg
        self.gradient = (0.0, 0.0)
        self.height_ref_m = 0.0

    def reset(self, feet: Sequence[Sequence[float]], yaw_rad: float) -> list[list[float]]:
        """Start from the plane of all four feet, unfiltered; the trunk-to-world rotation."""
        fit = fit_plane(feet)
        self.gradient = (0.0, 0.0) if fit is None else clip_gradient(*fit[2:], self._max_tilt_deg)
        rotation = self.rotation(yaw_rad)
        self.height_ref_m = centre_height(feet, range(len(feet)), self._hips, rotation)
        return rotation

    def update(
        self,
        feet: Sequence[Sequence[float]],
        stance: Sequence[bool],
        dt: float,
        yaw_rad: float,
        coming: tuple[int, Sequence[float]] | None = None,
    ) -> list[list[float]]:
        """Filter the plane of the stance feet and the centre height; the rotation to drive.
        `coming` (leg, foothold): fit that leg at its coming foothold instead (the support of
        the next stance); the reach cap still holds for the feet that stand now."""
        stand = [leg for leg, down in enumerate(stance) if down]
        fit_feet = feet
        legs = stand
        if coming is not None:
            fit_feet = list(feet)
            fit_feet[coming[0]] = coming[1]
            legs = sorted({*stand, coming[0]})
        fit = fit_plane([fit_feet[leg] for leg in legs])
        if fit is not None and dt > 0.0:
            gx, gy = clip_gradient(*fit[2:], self._max_tilt_deg)
            alpha = 1.0 - math.exp(-dt / self._tilt_tau_s)
            ox, oy = self.gradient
            self.gradient = (ox + alpha * (gx - ox), oy + alpha * (gy - oy))
        rotation = self.rotation(yaw_rad)
        if dt > 0.0:
            target = centre_height(fit_feet, legs, self._hips, rotation)
            alpha = 1.0 - math.exp(-dt / self._height_tau_s)
            self.height_ref_m += alpha * (target - self.height_ref_m)
            if self._max_hip_excess_m is not None and stand:
                self.height_ref_m = min(self.height_ref_m, self._reach_cap(feet, stand, rotation))
        return rotation

    def _reach_cap(
        self, feet: Sequence[Sequence[float]], legs: Sequence[int], rotation: list[list[float]]
    ) -> float:
        """Highest `height_ref_m` (centre height minus the standing height) at which no hip
        of `legs` stands more than `max_hip_excess_m` above the standing height over its foot."""
        excess = self._max_hip_excess_m
        return min(feet[leg][2] - hip_rise(rotation, self._hips[leg]) + excess for leg in legs)

    def rotation(self, yaw_rad: float) -> list[list[float]]:
        """Trunk-to-world rotation of the current plane at heading `yaw_rad`."""
        return rotation_zyx(*attitude(*self.gradient, yaw_rad), yaw_rad)

    def standing_pose(
        self,
        feet_world: Sequence[Sequence[float]],
        x_m: float,
        y_m: float,
        yaw_rad: float,
        standing_height_m: float,
    ) -> tuple[list[float], list[list[float]], list[float]]:
        """Placement of a robot whose feet are at `feet_world`: trunk centre (x, y, z), its
        rotation and (roll, pitch, yaw), tilted with the feet's plane (resets the filters)."""
        rotation = self.reset(feet_world, yaw_rad)
        roll, pitch = attitude(*self.gradient, yaw_rad)
        base = [x_m, y_m, self.height_ref_m + standing_height_m]
        return base, rotation, [roll, pitch, yaw_rad]
