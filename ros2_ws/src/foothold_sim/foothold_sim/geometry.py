"""Small plane-geometry and statics helpers of the crawl gait (plain numpy)."""

from __future__ import annotations

import math

import numpy as np


def smoothstep(s: float) -> float:
    """C1 ramp from 0 to 1 on [0, 1] (clipped outside)."""
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def rot_z(yaw: float) -> np.ndarray:
    """3 x 3 rotation about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_of(rotation: np.ndarray) -> float:
    """Heading (rad) of a trunk-to-world rotation matrix."""
    return math.atan2(rotation[1, 0], rotation[0, 0])


def wrap_angle(angle: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def shrink_triangle(tri: np.ndarray, margin_m: float) -> np.ndarray:
    """Triangle (3, 2) with each edge moved inward by `margin_m` (the incentre if too small)."""
    a, b, c = tri
    lengths = np.array([np.linalg.norm(b - c), np.linalg.norm(c - a), np.linalg.norm(a - b)])
    perimeter = lengths.sum()
    area2 = abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
    if perimeter < 1e-9:
        return tri.copy()
    incentre = (lengths[:, None] * tri).sum(axis=0) / perimeter
    inradius = area2 / perimeter
    if inradius <= margin_m:
        return np.repeat(incentre[None, :], 3, axis=0)
    # Homothety about the incentre moves every edge inward by the same distance.
    return incentre + (tri - incentre) * (1.0 - margin_m / inradius)


def closest_point_in_triangle(point: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """The point of the (closed, 2-D) triangle `tri` nearest to `point`."""
    a, b, c = tri
    if _inside(point, tri):
        return point.copy()
    best, best_d = a, math.inf
    for p0, p1 in ((a, b), (b, c), (c, a)):
        edge = p1 - p0
        denom = float(edge @ edge)
        t = 0.0 if denom < 1e-12 else min(max(float((point - p0) @ edge) / denom, 0.0), 1.0)
        candidate = p0 + t * edge
        dist = float(np.linalg.norm(point - candidate))
        if dist < best_d:
            best, best_d = candidate, dist
    return best.copy()


def _inside(point: np.ndarray, tri: np.ndarray) -> bool:
    """True when `point` lies inside or on the triangle."""
    signs = []
    for i in range(3):
        p0, p1 = tri[i], tri[(i + 1) % 3]
        signs.append((p1[0] - p0[0]) * (point[1] - p0[1]) - (p1[1] - p0[1]) * (point[0] - p0[0]))
    return all(s >= -1e-12 for s in signs) or all(s <= 1e-12 for s in signs)


def support_forces(feet_xy: np.ndarray, com_xy: np.ndarray, weight_n: float) -> np.ndarray:
    """Vertical foot forces (n,) carrying `weight_n` with zero moment about the CoM.

    Three feet: the barycentric coordinates of the CoM; four: the least-norm solution. Negative
    forces (CoM outside the support) are clipped and the rest rescaled to the weight.
    """
    n = feet_xy.shape[0]
    if n == 0:
        return np.zeros(0)
    a = np.empty((3, n))
    a[0] = 1.0
    a[1:] = (feet_xy - com_xy).T
    try:
        forces = a.T @ np.linalg.solve(a @ a.T, np.array([weight_n, 0.0, 0.0]))
    except np.linalg.LinAlgError:  # fewer than three feet or collinear feet
        forces = np.full(n, weight_n / n)
    forces = np.clip(forces, 0.0, None)
    total = forces.sum()
    return forces * (weight_n / total) if total > 1e-9 else np.full(n, weight_n / n)
