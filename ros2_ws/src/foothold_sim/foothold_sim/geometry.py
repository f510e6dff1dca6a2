"""Small plane-geometry and statics helpers of the crawl gait (plain Python and numpy)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

# support_forces solves its 3 x 3 system in closed form unless det / (Hadamard bound) is below
# this: there Cramer's rule loses digits, and LAPACK also decides what counts as singular.
MIN_DET_RATIO = 1e-6


def clamp(value: float, low: float, high: float) -> float:
    """`value` limited to [low, high]; NaN stays NaN, as with np.clip (a tenth of its time)."""
    return min(max(value, low), high)


def smoothstep(s: float) -> float:
    """C1 ramp from 0 to 1 on [0, 1] (clipped outside)."""
    s = clamp(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def rot_z(yaw: float) -> np.ndarray:
    """3 x 3 rotation about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_of(rotation: np.ndarray) -> float:
    """Heading (rad) of a trunk-to-world rotation matrix."""
    return math.atan2(rotation[1, 0], rotation[0, 0])


def quaternion_xyzw(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w; w >= 0) of a 3 x 3 rotation matrix (Shepperd's method)."""
    m = np.asarray(rotation, dtype=np.float64)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    k = int(np.argmax([m[0, 0], m[1, 1], m[2, 2], trace]))
    if k == 3:
        q = np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1], 1.0 + trace])
    else:
        i, j, n = k, (k + 1) % 3, (k + 2) % 3
        q = np.empty(4)
        q[i] = 1.0 + m[i, i] - m[j, j] - m[n, n]
        q[j] = m[i, j] + m[j, i]
        q[n] = m[n, i] + m[i, n]
        q[3] = m[n, j] - m[j, n]
    q /= np.linalg.norm(q)
    return -q if q[3] < 0.0 else q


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


def support_forces(feet_xy: npt.ArrayLike, com_xy: npt.ArrayLike, weight_n: float) -> np.ndarray:
    """Vertical foot forces (n,) carrying `weight_n` with zero moment about the CoM.

    Three feet: the barycentric coordinates of the CoM; four: the least-norm solution. Negative
    forces (CoM outside the support) are clipped and the rest rescaled to the weight.
    """
    cx, cy = float(com_xy[0]), float(com_xy[1])
    rel = [(x - cx, y - cy) for x, y in np.asarray(feet_xy, dtype=float).tolist()]
    n = len(rel)
    if n == 0:
        return np.zeros(0)
    forces = _least_norm_forces(rel, weight_n)
    if forces is None:  # fewer than three feet, collinear or nearly so
        forces = _least_norm_forces_lapack(rel, weight_n)
    forces = [max(f, 0.0) for f in forces]  # NaN stays NaN, as with np.clip
    total = sum(forces)
    if not total > 1e-9:
        return np.full(n, weight_n / n)
    scale = weight_n / total
    return np.array([f * scale for f in forces])


def _least_norm_forces(rel: list[tuple[float, float]], weight_n: float) -> list[float] | None:
    """Least-norm forces f with sum(f) = W and sum(f r) = 0 for feet at `rel` from the CoM,
    f = A^T (A A^T)^-1 (W, 0, 0) with A = [1; x; y], by Cramer's rule on the 3 x 3 system
    (a tenth of the time of np.linalg.solve); None when that system is too ill-conditioned."""
    m01 = m02 = m11 = m12 = m22 = 0.0
    for x, y in rel:
        m01 += x
        m02 += y
        m11 += x * x
        m12 += x * y
        m22 += y * y
    m00 = float(len(rel))
    # First column of the cofactor matrix: (A A^T)^-1 (W, 0, 0) = W / det * cofactors.
    c0 = m11 * m22 - m12 * m12
    c1 = m02 * m12 - m01 * m22
    c2 = m01 * m12 - m02 * m11
    det = m00 * c0 + m01 * c1 + m02 * c2
    # det <= m00 m11 m22 (Hadamard, the matrix is positive semi-definite); False on NaN.
    if not det > MIN_DET_RATIO * m00 * m11 * m22:
        return None
    k0, k1, k2 = weight_n * c0 / det, weight_n * c1 / det, weight_n * c2 / det
    return [k0 + k1 * x + k2 * y for x, y in rel]


def _least_norm_forces_lapack(rel: list[tuple[float, float]], weight_n: float) -> np.ndarray:
    """The same least-norm forces by LAPACK; equal shares when the system is singular."""
    n = len(rel)
    a = np.empty((3, n))
    a[0] = 1.0
    a[1:] = np.array(rel).T
    try:
        return a.T @ np.linalg.solve(a @ a.T, np.array([weight_n, 0.0, 0.0]))
    except np.linalg.LinAlgError:
        return np.full(n, weight_n / n)
