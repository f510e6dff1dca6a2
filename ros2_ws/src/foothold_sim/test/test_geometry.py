"""Closed-form statics helpers against numpy references: support forces, clamp."""

from __future__ import annotations

import math

import numpy as np
import pytest

from foothold_sim.geometry import clamp, support_forces

WEIGHT_N = 230.0


def lapack_support_forces(feet_xy: np.ndarray, com_xy: np.ndarray, weight_n: float):
    """The numpy formulation: least-norm solve by LAPACK, equal shares if singular, then
    negative forces clipped and the rest rescaled."""
    n = len(feet_xy)
    a = np.empty((3, n))  # built as before the closed form: near-singular results depend on
    a[0] = 1.0  # the memory layout (BLAS summation order), so keep it identical
    a[1:] = (feet_xy - com_xy).T
    try:
        forces = a.T @ np.linalg.solve(a @ a.T, np.array([weight_n, 0.0, 0.0]))
    except np.linalg.LinAlgError:
        forces = np.full(n, weight_n / n)
    forces = np.clip(forces, 0.0, None)
    total = forces.sum()
    return forces * (weight_n / total) if total > 1e-9 else np.full(n, weight_n / n)


@pytest.mark.parametrize('n_feet', [3, 4])
def test_support_forces_equal_the_lapack_solution_on_random_stances(n_feet):
    rng = np.random.default_rng(n_feet)
    for _ in range(2000):
        feet = rng.uniform(-0.5, 0.5, (n_feet, 2))
        com = rng.uniform(-0.6, 0.6, 2)  # inside and outside the support
        forces = support_forces(feet, com, WEIGHT_N)
        assert forces.shape == (n_feet,)
        assert np.allclose(
            forces, lapack_support_forces(feet, com, WEIGHT_N), rtol=1e-12, atol=1e-9
        )


def test_support_forces_balance_the_weight_without_moment_inside_the_support():
    feet = np.array([[0.3, 0.25], [0.3, -0.25], [-0.3, 0.25], [-0.3, -0.25]])
    com = np.array([0.05, -0.02])
    forces = support_forces(feet, com, WEIGHT_N)
    assert forces.sum() == pytest.approx(WEIGHT_N, rel=1e-12)
    assert forces @ (feet - com) == pytest.approx([0.0, 0.0], abs=1e-9)


@pytest.mark.parametrize(
    'feet',
    [
        [[0.1, 0.2]],  # one foot
        [[0.1, 0.2], [-0.3, 0.1]],  # two feet
        [[0.0, 0.0], [0.2, 0.1], [0.4, 0.2]],  # collinear
        [[0.0, 0.0], [0.2, 0.1], [0.4, 0.2 + 1e-9]],  # nearly collinear
        [[0.1, 0.1], [0.1, 0.1], [0.1, 0.1], [0.1, 0.1]],  # all on one spot
    ],
)
def test_degenerate_stances_give_what_lapack_gives(feet):
    feet = np.array(feet)
    com = np.array([0.15, 0.05])
    assert np.array_equal(
        support_forces(feet, com, WEIGHT_N), lapack_support_forces(feet, com, WEIGHT_N)
    )


def test_no_feet_and_nan_feet():
    assert support_forces(np.zeros((0, 2)), np.zeros(2), WEIGHT_N).shape == (0,)
    feet = np.array([[0.3, 0.2], [math.nan, -0.2], [-0.3, 0.2]])
    assert np.array_equal(
        support_forces(feet, np.zeros(2), WEIGHT_N), np.full(3, WEIGHT_N / 3)
    )  # as the LAPACK formulation gives


def test_clamp_equals_np_clip_and_keeps_nan():
    rng = np.random.default_rng(0)
    for value in [*rng.normal(size=200), -0.0, math.inf, -math.inf]:
        assert clamp(value, -0.5, 0.7) == np.clip(value, -0.5, 0.7)
    assert math.isnan(clamp(math.nan, -1.0, 1.0))


def test_quaternion_of_a_rotation_matrix_matches_pybullet():
    import pybullet

    from foothold_sim.geometry import quaternion_xyzw

    rng = np.random.default_rng(4)
    quaternions = rng.normal(size=(200, 4))
    quaternions /= np.linalg.norm(quaternions, axis=1, keepdims=True)
    quaternions[:3] = [[0, 0, 0, 1], [1, 0, 0, 0], [0, 0.6, 0.8, 0]]  # w = 0 and the identity
    for q in quaternions:
        matrix = np.asarray(pybullet.getMatrixFromQuaternion(q.tolist())).reshape(3, 3)
        expected = -q if q[3] < 0 else q
        got = quaternion_xyzw(matrix)
        assert np.allclose(got, expected, atol=1e-9) or (
            abs(q[3]) < 1e-12 and np.allclose(got, -expected, atol=1e-9)
        )
