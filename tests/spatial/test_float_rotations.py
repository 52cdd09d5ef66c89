"""The plain-float rotations against their numpy forms; the Newton polar step and its drift."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError
from inhand.spatial.float_rotations import (
    matmul_floats,
    mul_transpose_floats,
    nearest_rotation_floats,
    rotation_angle_floats,
    so3_exp_floats,
    so3_log_floats,
)
from inhand.spatial.rotations import (
    axis_angle_to_matrix,
    mean_rotation,
    so3_exp,
    so3_log,
    swing_twist,
)


def _random_rotations(seed: int, n: int) -> np.ndarray:
    return np.asarray(Rotation.random(n, random_state=seed).as_matrix(), dtype=float)


def _polar(M: np.ndarray) -> np.ndarray:
    U, _, Vt = np.linalg.svd(M)
    return np.asarray(U @ Vt)


def test_products_match_numpy() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        A, B = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
        np.testing.assert_allclose(matmul_floats(A.tolist(), B.tolist()), A @ B, atol=1e-14)
        np.testing.assert_allclose(mul_transpose_floats(A.tolist(), B.tolist()), A @ B.T,
                                   atol=1e-14)  # fmt: skip


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-4, 0.5, 2.0, math.pi - 2e-3, math.pi - 1e-4])
def test_exp_log_and_angle_round_trip(angle: float) -> None:
    u = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    w = tuple((u * angle).tolist())
    R = so3_exp_floats(*w)
    np.testing.assert_allclose(R, Rotation.from_rotvec(w).as_matrix(), atol=1e-15)
    np.testing.assert_allclose(so3_log_floats(R), w, atol=1e-11)  # the scipy route near pi
    assert rotation_angle_floats(R) == pytest.approx(angle, abs=1e-15)
    np.testing.assert_array_equal(so3_exp(w), np.array(R))  # the numpy forms are these
    np.testing.assert_array_equal(so3_log(np.array(R)), np.array(so3_log_floats(R)))


def test_swing_twist_matches_the_numpy_decomposition() -> None:
    """Twist from the quaternion, swing as the angle of R R_twist^T, by numpy (the old route)."""
    Rs = _random_rotations(1, 200)
    axes = np.random.default_rng(1).normal(size=(200, 3))
    for R, a in zip(Rs, axes, strict=True):
        u = a / np.linalg.norm(a)
        q = Rotation.from_matrix(R).as_quat(scalar_first=True)
        twist = 2.0 * math.atan2(float(q[1:] @ u), float(q[0]))
        twist = (twist + math.pi) % (2.0 * math.pi) - math.pi
        R_swing = R @ axis_angle_to_matrix(u, twist).T
        swing = float(np.linalg.norm(Rotation.from_matrix(R_swing).as_rotvec()))
        got_twist, got_swing = swing_twist(R, a)
        assert got_twist == pytest.approx(twist, abs=1e-12)
        assert got_swing == pytest.approx(swing, abs=1e-9)


def test_newton_step_is_the_polar_factor_near_a_rotation() -> None:
    rng = np.random.default_rng(2)
    for Q in _random_rotations(2, 100):
        for size in (1e-15, 1e-13):  # a few ulp (a product of rotations) and more
            S = rng.normal(size=(3, 3)) * size
            M = Q @ (np.eye(3) + S + S.T)
            got = np.array(nearest_rotation_floats(M.tolist()))
            np.testing.assert_allclose(got, _polar(M), atol=2e-15)
            np.testing.assert_allclose(got.T @ got, np.eye(3), atol=2e-15)
        np.testing.assert_allclose(nearest_rotation_floats(Q.tolist()), Q, atol=1e-15)


def test_far_from_a_rotation_goes_to_the_svd() -> None:
    Q = _random_rotations(3, 1)[0]
    M = Q @ np.diag([2.0, 0.5, 1.0]) + 1e-3
    np.testing.assert_allclose(nearest_rotation_floats(M.tolist()), _polar(M), atol=1e-14)


def test_composed_rotations_do_not_drift_over_100k_steps() -> None:
    """R <- polar(exp(w) R): the orthonormality defect stays at rounding, the angle exact."""
    w = (2e-3, -1.1e-3, 0.7e-3)  # rad per step
    step = so3_exp_floats(*w)
    R = so3_exp_floats(0.0, 0.0, 0.0)
    n = 100_000
    worst = 0.0
    for i in range(n):
        R = nearest_rotation_floats(matmul_floats(step, R))
        if i % 1000 == 0:
            M = np.array(R)
            worst = max(worst, float(np.abs(M.T @ M - np.eye(3)).max()))
    M = np.array(R)
    worst = max(worst, float(np.abs(M.T @ M - np.eye(3)).max()))
    assert worst < 1e-15
    assert np.linalg.det(M) == pytest.approx(1.0, abs=1e-15)
    expected = so3_exp(np.array(w) * n)  # a constant turn integrates to its exponential
    np.testing.assert_allclose(M, expected, atol=1e-12)


@pytest.mark.parametrize("spread_rad", [0.0, 0.01, 0.3, 1.5, 3.0])
def test_mean_rotation_equals_scipys_chordal_mean(spread_rad: float) -> None:
    """The mean from the summed matrices is scipy's quaternion mean (to rounding), for tight
    windows and for rotations spread over half turns."""
    rng = np.random.default_rng(int(spread_rad * 100))
    for k in range(10):
        base = Rotation.random(random_state=k)
        rots = base * Rotation.from_rotvec(rng.normal(scale=spread_rad, size=(1 + 3 * k, 3)))
        got, want = mean_rotation(rots.as_matrix()), rots.mean().as_matrix()
        np.testing.assert_allclose(got, want, rtol=0, atol=5e-15 if spread_rad < 3 else 1e-9)
        np.testing.assert_allclose(got @ got.T, np.eye(3), rtol=0, atol=1e-15)


def test_mean_rotation_refuses_bad_input() -> None:
    for bad in (np.zeros((0, 3, 3)), np.eye(3), np.full((2, 3, 3), np.nan)):
        with pytest.raises(ConfigError, match="mean_rotation"):
            mean_rotation(bad)
