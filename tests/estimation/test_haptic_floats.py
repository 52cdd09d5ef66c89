"""The tracker's float kernels give the numbers of the checked numpy functions they stand for."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inhand.errors import SensorError
from inhand.estimation.gaussian_fusion import fuse_hand_estimates
from inhand.estimation.haptic_floats import (
    HandTrack,
    contact_angle,
    contact_angle_gradient,
    fuse_separate,
    hand_estimate,
    start_covariance,
    wrap,
)
from inhand.estimation.haptic_tracking import (
    HandPoseEstimate,
    HapticTrackInit,
    estimate_object_pose,
)
from inhand.estimation.wrench_contact import contact_angle_gradient as grad_np
from inhand.estimation.wrench_contact import estimate_circular_contact
from inhand.spatial.se2 import rot2, se2_from_params, se2_params, wrap_angle

R0 = 0.05


def _random_psd(rng: np.random.Generator, scale: float) -> np.ndarray:
    A = rng.normal(size=(3, 3)) * scale
    return A @ A.T


def test_wrap_is_wrap_angle_bit_for_bit() -> None:
    for a in [
        *np.random.default_rng(0).uniform(-40, 40, 2000),
        math.pi,
        -math.pi,
        0.0,
        7 * math.pi,
    ]:
        assert wrap(float(a)) == float(wrap_angle(float(a)))


def test_contact_angle_and_gradient_are_eq_4_and_its_derivative() -> None:
    rng = np.random.default_rng(1)
    for _ in range(2000):
        f = rng.normal(size=2) * 3
        tau = float(rng.uniform(-1.2, 1.2) * R0 * np.hypot(*f))
        c = estimate_circular_contact(f, tau, R0, min_force_n=0.5)
        a = contact_angle(float(f[0]), float(f[1]), tau, R0, 0.5)
        assert (a is None) == (not c.valid)
        if a is None:
            continue
        assert a == pytest.approx(c.alpha_rad, abs=1e-15)
        g = contact_angle_gradient(float(f[0]), float(f[1]), tau, R0)
        try:
            ref = grad_np(f, tau, R0)
        except SensorError:
            assert g is None
            continue
        np.testing.assert_allclose(g, ref, rtol=1e-13, atol=0)


def test_one_hand_is_estimate_object_pose() -> None:
    rng = np.random.default_rng(2)
    for _ in range(300):
        X_WH_0, X_W3_0, X_WH = (rng.uniform([-0.5, -0.5, -4], [0.5, 0.5, 4]) for _ in range(3))
        alpha0 = float(rng.uniform(-math.pi, math.pi))
        var0 = float(rng.uniform(0, 1e-4))
        init = HapticTrackInit(
            alpha_h0_rad=alpha0, X_W3_0=X_W3_0, X_WH_0=X_WH_0, alpha_h0_var_rad2=var0
        )
        X_H3 = se2_params(np.linalg.inv(se2_from_params(X_WH_0)) @ se2_from_params(X_W3_0))
        track = HandTrack(alpha0_rad=alpha0, alpha0_var_rad2=var0, X_H3_0=tuple(X_H3))
        alpha = alpha0 + float(rng.uniform(-2.5, 2.5))
        f = -rng.uniform(0.5, 5) * np.array([math.cos(alpha), math.sin(alpha)]) + rng.normal(size=2)
        tau = float(rng.uniform(-0.9, 0.9) * R0 * np.hypot(*f))
        S = _random_psd(rng, 1e-2)
        slip, normal, floor = 1.3e-5, 3e-6, math.radians(0.05)
        ref = estimate_object_pose(
            init, X_WH, f, tau, R0, S, cov_floor=[0, 0, floor**2], slip_std_m=slip,
            normal_std_m=normal, min_force_n=0.3,
        )  # fmt: skip
        ok, pose, cov, d = hand_estimate(
            track, tuple(X_WH), (float(f[0]), float(f[1]), tau), tuple(map(tuple, S)), R0, 0.3,
            (slip**2, normal**2, floor**2),
        )  # fmt: skip
        assert ok == ref.valid
        if ok:
            np.testing.assert_allclose(pose[:2], ref.pose[:2], rtol=0, atol=1e-13)
            assert float(wrap_angle(pose[2] - ref.pose[2])) == pytest.approx(0, abs=1e-13)
            np.testing.assert_allclose(cov, ref.cov, rtol=1e-10, atol=1e-22)
            assert d == pytest.approx(ref.delta_alpha_rad, abs=1e-13)


def test_separate_fusion_is_eq_14_as_fuse_hand_estimates() -> None:
    rng = np.random.default_rng(3)
    for _ in range(500):
        ests = []
        for _ in range(2):
            p = rng.uniform([-1, -1, -math.pi], [1, 1, math.pi])
            ests.append(HandPoseEstimate(True, p, _random_psd(rng, 1e-3) + np.eye(3) * 1e-9))
        ref = fuse_hand_estimates(ests)
        got = fuse_separate(*((tuple(e.pose), e.cov.tolist()) for e in ests))
        assert got is not None
        np.testing.assert_allclose(got[0][:2], ref.pose[:2], rtol=0, atol=1e-12)
        assert float(wrap_angle(got[0][2] - ref.pose[2])) == pytest.approx(0, abs=1e-12)
        np.testing.assert_allclose(got[1], ref.cov, rtol=1e-8, atol=1e-20)


def test_separate_fusion_of_two_exact_estimates_along_one_line_is_undefined() -> None:
    u = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1e-4]])
    assert fuse_separate(((0, 0, 0), u.tolist()), ((0.1, 0, 0), u.tolist())) is None


def test_start_covariance_is_b_sigma_b_transpose() -> None:
    rng = np.random.default_rng(4)
    S0 = _random_psd(rng, 1e-3)
    B = np.eye(3)
    B[:2, :2] = rot2(0.7)
    np.testing.assert_allclose(start_covariance(S0.tolist(), 0.2, 0.9), B @ S0 @ B.T, atol=1e-18)
