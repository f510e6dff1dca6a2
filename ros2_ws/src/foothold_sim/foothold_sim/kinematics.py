"""Analytic leg kinematics of the StarlETH-like robot (plain Python/numpy, no pybullet).

Leg chain (see robot_description): HAA about trunk x at the hip, HFE about y, thigh of length
l1 along -z, KFE about y, shank of length l2 along -z to the foot-ball centre. With zero angles
the leg points straight down. Positions are in the trunk frame; angles in radians.

inverse, jacobian and joint_torques run every gait tick on four legs: they loop over the legs
with math.* on floats, which is several times faster than numpy calls on arrays of four.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from foothold_sim.geometry import clamp
from foothold_sim.robot_description import FOOT_IDS, RobotParams

MAX_COS_KNEE = 0.999  # the knee never quite straightens: inverse stays away from the singularity


class LegKinematics:
    """Forward/inverse kinematics and Jacobians of the four legs (arrays over legs)."""

    def __init__(self, params: RobotParams) -> None:
        """Cache hip positions, link lengths, knee signs and joint limits."""
        self.params = params
        self.l1 = params.thigh_length_m
        self.l2 = params.shank_length_m
        self.hips = np.array([params.hip_position_m(f) for f in FOOT_IDS])  # (4, 3)
        self.knee_signs = np.array([params.knee_sign(f) for f in FOOT_IDS])  # (4,)
        lower, upper = [], []
        for foot in FOOT_IDS:
            k_lo, k_hi = params.kfe_limits_rad(foot)
            lower += [-params.haa_limit_rad, -params.hfe_limit_rad, k_lo]
            upper += [params.haa_limit_rad, params.hfe_limit_rad, k_hi]
        self.q_lower = np.array(lower).reshape(4, 3)
        self.q_upper = np.array(upper).reshape(4, 3)
        # Plain-float copies for the per-leg loops.
        self._hips = self.hips.tolist()
        self._knee_signs = self.knee_signs.tolist()
        self._limits = [
            list(zip(lo, hi)) for lo, hi in zip(self.q_lower.tolist(), self.q_upper.tolist())
        ]
        self._l1_sq, self._l2_sq = self.l1**2, self.l2**2
        self._two_l1_l2 = 2.0 * self.l1 * self.l2

    def forward(self, q: np.ndarray) -> np.ndarray:
        """Foot-centre positions (4, 3) in the trunk frame for joint angles q (4, 3)."""
        q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2]
        vx = -self.l1 * np.sin(q2) - self.l2 * np.sin(q2 + q3)
        vz = -self.l1 * np.cos(q2) - self.l2 * np.cos(q2 + q3)
        out = np.empty((q.shape[0], 3))
        out[:, 0] = vx
        out[:, 1] = -np.sin(q1) * vz
        out[:, 2] = np.cos(q1) * vz
        return out + self.hips[: q.shape[0]]

    def inverse(self, feet: npt.ArrayLike) -> np.ndarray:
        """Joint angles (4, 3) placing the foot centres at `feet` (4, 3, trunk frame).

        Unreachable targets are pulled onto the workspace boundary, and angles are clipped to
        the joint limits, so the result is always a valid command.
        """
        rows = np.asarray(feet, dtype=float).tolist()
        return np.array([self._leg_inverse(leg, *foot) for leg, foot in enumerate(rows)])

    def jacobian(self, q: npt.ArrayLike) -> np.ndarray:
        """Foot-position Jacobians (n, 3, 3): d(foot, trunk frame) / d(HAA, HFE, KFE)."""
        return np.array(
            [self._leg_jacobian(*angles) for angles in np.asarray(q, dtype=float).tolist()]
        )

    def joint_torques(self, q: npt.ArrayLike, foot_forces: npt.ArrayLike) -> np.ndarray:
        """Joint torques (n, 3) tau = J(q)^T f of legs whose feet push with `foot_forces`
        (n, 3, trunk frame): the statics of a leg carrying a load."""
        out = []
        for angles, force in zip(
            np.asarray(q, dtype=float).tolist(), np.asarray(foot_forces, dtype=float).tolist()
        ):
            (_, j01, j02), (j10, j11, j12), (j20, j21, j22) = self._leg_jacobian(*angles)
            fx, fy, fz = force
            # Column j of the Jacobian dotted with f; j00 is always 0.
            out.append(
                [
                    j10 * fy + j20 * fz,
                    j01 * fx + j11 * fy + j21 * fz,
                    j02 * fx + j12 * fy + j22 * fz,
                ]
            )
        return np.array(out)

    # -- one leg ----------------------------------------------------------------------------
    def _leg_inverse(self, leg: int, fx: float, fy: float, fz: float) -> list[float]:
        """Clipped joint angles (HAA, HFE, KFE) of leg `leg` for a foot at (fx, fy, fz)."""
        hx, hy, hz = self._hips[leg]
        x, y, z = fx - hx, fy - hy, fz - hz
        q1 = math.atan2(y, -z)
        d = math.hypot(y, z)
        reach_sq = x * x + d * d
        cos_knee = (reach_sq - self._l1_sq - self._l2_sq) / self._two_l1_l2
        q3 = self._knee_signs[leg] * math.acos(clamp(cos_knee, -1.0, MAX_COS_KNEE))
        q2 = math.atan2(-x, d) - math.atan2(
            self.l2 * math.sin(q3), self.l1 + self.l2 * math.cos(q3)
        )
        (lo1, hi1), (lo2, hi2), (lo3, hi3) = self._limits[leg]
        return [clamp(q1, lo1, hi1), clamp(q2, lo2, hi2), clamp(q3, lo3, hi3)]

    def _leg_jacobian(self, q1: float, q2: float, q3: float) -> tuple[tuple[float, ...], ...]:
        """3 x 3 Jacobian (rows x, y, z of the foot; columns HAA, HFE, KFE) of one leg."""
        s1, c1 = _sin_cos(q1)
        s2, c2 = _sin_cos(q2)
        s23, c23 = _sin_cos(q2 + q3)
        l1, l2 = self.l1, self.l2
        vz = -l1 * c2 - l2 * c23  # foot below the HAA axis in the leg plane
        dvx2 = -l1 * c2 - l2 * c23
        dvz2 = l1 * s2 + l2 * s23
        dvx3 = -l2 * c23
        dvz3 = l2 * s23
        return (
            (0.0, dvx2, dvx3),
            (-c1 * vz, -s1 * dvz2, -s1 * dvz3),
            (-s1 * vz, c1 * dvz2, c1 * dvz3),
        )


def _sin_cos(angle: float) -> tuple[float, float]:
    """(sin, cos) of `angle`; NaN for an infinite angle (exploded physics) as numpy gives,
    where math.sin would raise."""
    if math.isinf(angle):
        return math.nan, math.nan
    return math.sin(angle), math.cos(angle)
