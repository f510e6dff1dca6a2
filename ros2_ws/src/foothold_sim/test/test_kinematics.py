"""Per-leg kinematics against the vectorised numpy formulas: inverse, Jacobian, J^T f."""

from __future__ import annotations

import math

import numpy as np
import pytest

from foothold_sim.kinematics import MAX_COS_KNEE, LegKinematics
from foothold_sim.robot_description import RobotParams


@pytest.fixture(scope='module')
def kin():
    return LegKinematics(RobotParams())


def numpy_inverse(kin: LegKinematics, feet: np.ndarray) -> np.ndarray:
    """Inverse kinematics of all legs at once in numpy (the reference formulation)."""
    rel = feet - kin.hips
    x, y, z = rel[:, 0], rel[:, 1], rel[:, 2]
    d = np.hypot(y, z)
    cos_knee = (x * x + d * d - kin.l1**2 - kin.l2**2) / (2.0 * kin.l1 * kin.l2)
    q3 = kin.knee_signs * np.arccos(np.clip(cos_knee, -1.0, MAX_COS_KNEE))
    q2 = np.arctan2(-x, d) - np.arctan2(kin.l2 * np.sin(q3), kin.l1 + kin.l2 * np.cos(q3))
    q = np.stack((np.arctan2(y, -z), q2, q3), axis=1)
    return np.clip(q, kin.q_lower, kin.q_upper)


def numpy_jacobian(kin: LegKinematics, q: np.ndarray) -> np.ndarray:
    """Jacobians (n, 3, 3) of all legs at once in numpy (the reference formulation)."""
    q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2]
    vz = -kin.l1 * np.cos(q2) - kin.l2 * np.cos(q2 + q3)
    dvz2 = kin.l1 * np.sin(q2) + kin.l2 * np.sin(q2 + q3)
    dvx3, dvz3 = -kin.l2 * np.cos(q2 + q3), kin.l2 * np.sin(q2 + q3)
    s1, c1 = np.sin(q1), np.cos(q1)
    jac = np.zeros((len(q), 3, 3))
    jac[:, 1, 0], jac[:, 2, 0] = -c1 * vz, -s1 * vz
    jac[:, 0, 1], jac[:, 1, 1], jac[:, 2, 1] = vz, -s1 * dvz2, c1 * dvz2
    jac[:, 0, 2], jac[:, 1, 2], jac[:, 2, 2] = dvx3, -s1 * dvz3, c1 * dvz3
    return jac


def test_inverse_equals_numpy_formulas_on_reachable_and_unreachable_targets(kin):
    rng = np.random.default_rng(0)
    for scale in (0.1, 0.3, 1.0):  # near the nominal stance .. far out of reach
        for _ in range(300):
            feet = kin.hips + rng.normal(0.0, scale, (4, 3)) + [0.0, 0.0, -0.3]
            q = kin.inverse(feet)
            assert q.shape == (4, 3)
            assert np.allclose(q, numpy_inverse(kin, feet), rtol=0.0, atol=1e-12)
            assert np.all(q >= kin.q_lower) and np.all(q <= kin.q_upper)


def test_jacobian_and_joint_torques_equal_numpy_formulas(kin):
    rng = np.random.default_rng(1)
    for _ in range(300):
        q = rng.uniform(kin.q_lower, kin.q_upper)
        jac = kin.jacobian(q)
        assert np.allclose(jac, numpy_jacobian(kin, q), rtol=0.0, atol=1e-14)
        forces = rng.normal(0.0, 80.0, (4, 3))
        assert np.allclose(
            kin.joint_torques(q, forces),
            np.einsum('lkj,lk->lj', jac, forces),
            rtol=1e-12,
            atol=1e-11,
        )


def test_non_finite_angles_give_nan_not_an_error(kin):
    q = np.zeros((4, 3))
    q[1, 1] = math.inf
    q[2, 0] = math.nan
    jac = kin.jacobian(q)
    assert np.isnan(jac[1]).any() and np.isnan(jac[2]).any()
    assert np.isfinite(jac[[0, 3]]).all()
    assert np.isnan(kin.joint_torques(q, np.ones((4, 3)))[1]).all()
    feet = kin.forward(np.zeros((4, 3)))
    feet[3, 2] = math.nan
    q_back = kin.inverse(feet)
    assert np.isnan(q_back[3]).any() and np.isfinite(q_back[:3]).all()
