"""Analytic leg kinematics of the StarlETH-like robot (plain numpy, no pybullet).

Leg chain (see robot_description): HAA about trunk x at the hip, HFE about y, thigh of length
l1 along -z, KFE about y, shank of length l2 along -z to the foot-ball centre. With zero angles
the leg points straight down. Positions are in the trunk frame; angles in radians.
"""

from __future__ import annotations

import numpy as np

from foothold_sim.robot_description import FOOT_IDS, RobotParams


class LegKinematics:
    """Forward/inverse kinematics and Jacobians of the four legs (vectorised over legs)."""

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

    def inverse(self, feet: np.ndarray) -> np.ndarray:
        """Joint angles (4, 3) placing the foot centres at `feet` (4, 3, trunk frame).

        Unreachable targets are pulled onto the workspace boundary, and angles are clipped to
        the joint limits, so the result is always a valid command.
        """
        rel = feet - self.hips
        x, y, z = rel[:, 0], rel[:, 1], rel[:, 2]
        q1 = np.arctan2(y, -z)
        d = np.hypot(y, z)
        reach_sq = x * x + d * d
        cos_knee = (reach_sq - self.l1 ** 2 - self.l2 ** 2) / (2.0 * self.l1 * self.l2)
        q3 = self.knee_signs * np.arccos(np.clip(cos_knee, -1.0, 0.999))
        q2 = np.arctan2(-x, d) - np.arctan2(self.l2 * np.sin(q3), self.l1 + self.l2 * np.cos(q3))
        q = np.stack((q1, q2, q3), axis=1)
        return np.clip(q, self.q_lower, self.q_upper)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Foot-position Jacobians (4, 3, 3): d(foot, trunk frame) / d(HAA, HFE, KFE)."""
        q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2]
        s1, c1 = np.sin(q1), np.cos(q1)
        s2, c2 = np.sin(q2), np.cos(q2)
        s23, c23 = np.sin(q2 + q3), np.cos(q2 + q3)
        vz = -self.l1 * c2 - self.l2 * c23
        dvx2 = -self.l1 * c2 - self.l2 * c23
        dvz2 = self.l1 * s2 + self.l2 * s23
        dvx3 = -self.l2 * c23
        dvz3 = self.l2 * s23
        jac = np.zeros((q.shape[0], 3, 3))
        jac[:, 1, 0] = -c1 * vz
        jac[:, 2, 0] = -s1 * vz
        jac[:, 0, 1] = dvx2
        jac[:, 1, 1] = -s1 * dvz2
        jac[:, 2, 1] = c1 * dvz2
        jac[:, 0, 2] = dvx3
        jac[:, 1, 2] = -s1 * dvz3
        jac[:, 2, 2] = c1 * dvz3
        return jac
