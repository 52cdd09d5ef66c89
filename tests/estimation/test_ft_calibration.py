"""F/T calibration regressions (s5 Eqs. A1-A6) on synthetic ground truth."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError
from inhand.estimation.ft_calibration import (
    MIN_FORCE_POSES,
    FTCalibration,
    fit_force_calibration,
    fit_torque_calibration,
)
from inhand.sensors.readings import Wrench
from inhand.sensors.wrist_ft import GainBias

MASS, G = 0.5, 9.81
R_COM = np.array([0.02, -0.03, 0.05])
C, F0 = np.array([1.07, 0.93, 1.02]), np.array([0.31, -0.42, 0.12])
GT, TAU0 = np.array([0.95, 1.06, 0.98]), np.array([0.007, -0.004, 0.009])


def _poses(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Expected forces and torques for n random orientations: f~ = m g_S, tau~ = r x f~."""
    rot = Rotation.random(n, rng=np.random.default_rng(seed))
    f_exp = MASS * rot.inv().apply([0.0, 0.0, -G])
    return f_exp, np.cross(R_COM, f_exp)


def _raw(f_exp: np.ndarray, tau_exp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """What the sensor with errors C, F0, GT, TAU0 reports (its own model, GainBias)."""
    sensor_errors = GainBias(tuple(C), tuple(F0), tuple(GT), tuple(TAU0))
    w = np.array([sensor_errors(np.r_[f, t]) for f, t in zip(f_exp, tau_exp, strict=True)])
    return w[:, :3], w[:, 3:]


@pytest.mark.parametrize("method", ["magnitude", "vector"])
def test_noise_free_data_recover_the_injected_errors_exactly(method: str) -> None:
    f_exp, tau_exp = _poses(12)
    f_raw, tau_raw = _raw(f_exp, tau_exp)
    c, f0 = fit_force_calibration(f_raw, f_exp, method=method)  # type: ignore[arg-type]
    np.testing.assert_allclose(c, C, rtol=1e-8)
    np.testing.assert_allclose(f0, F0, atol=1e-8)
    g, tau0 = fit_torque_calibration(tau_raw, tau_exp)
    np.testing.assert_allclose(g, GT, rtol=1e-9)
    np.testing.assert_allclose(tau0, TAU0, atol=1e-11)


def test_noisy_data_recover_gains_to_the_noise_level() -> None:
    """Averaged hand-2 noise (0.019 N / sqrt(200)): the fit error scales with it."""
    f_exp, tau_exp = _poses(24, seed=3)
    f_raw, tau_raw = _raw(f_exp, tau_exp)
    rng = np.random.default_rng(11)
    sigma_f, sigma_t = 0.019 / np.sqrt(200), 2.7e-4 / np.sqrt(200)
    cal = FTCalibration.fit(
        f_raw + rng.normal(0.0, sigma_f, f_raw.shape),
        f_exp,
        tau_raw + rng.normal(0.0, sigma_t, tau_raw.shape),
        tau_exp,
    )
    # expected errors ~ sigma / |f| ~ 3e-4 of a gain and ~ sigma of a bias; 10x margin
    np.testing.assert_allclose(cal.c, C, rtol=3e-3)
    np.testing.assert_allclose(cal.f0, F0, atol=10 * sigma_f)
    np.testing.assert_allclose(cal.g, GT, rtol=3e-3)
    np.testing.assert_allclose(cal.tau0, TAU0, atol=10 * sigma_t)
    noisier = fit_force_calibration(f_raw + rng.normal(0.0, 30 * sigma_f, f_raw.shape), f_exp)
    assert np.max(np.abs(noisier[1] - F0)) > np.max(np.abs(cal.f0 - F0))


def test_the_magnitude_fit_needs_no_imu_alignment_but_the_vector_fit_does() -> None:
    """Eq. A1 uses only |f~|: an unknown IMU-to-S rotation leaves it exact."""
    f_exp, tau_exp = _poses(16, seed=5)
    f_raw, _ = _raw(f_exp, tau_exp)
    misaligned = Rotation.from_rotvec([0.0, 0.0, 0.3]).apply(f_exp)
    c, f0 = fit_force_calibration(f_raw, misaligned, method="magnitude")
    np.testing.assert_allclose(c, C, rtol=1e-8)
    np.testing.assert_allclose(f0, F0, atol=1e-8)
    c_v, _ = fit_force_calibration(f_raw, misaligned, method="vector")
    assert np.max(np.abs(c_v - C)) > 0.01


def test_apply_inverts_the_sensor_model_and_keeps_the_reading_metadata() -> None:
    cal = FTCalibration(c=C, f0=F0, g=GT, tau0=TAU0)
    f_true, tau_true = np.array([1.0, -2.0, 3.0]), np.array([0.05, 0.1, -0.2])
    w = GainBias(tuple(C), tuple(F0), tuple(GT), tuple(TAU0))(np.r_[f_true, tau_true])
    reading = Wrench(t=1.5, force_S=w[:3], torque_S=w[3:], frame="hand1_ft", saturated=True)
    out = cal.apply(reading)
    np.testing.assert_allclose(out.force_S, f_true, atol=1e-12)
    np.testing.assert_allclose(out.torque_S, tau_true, atol=1e-12)
    assert (out.t, out.frame, out.saturated, out.valid) == (1.5, "hand1_ft", True, True)
    same = FTCalibration.identity().apply(reading)
    np.testing.assert_array_equal(same.force_S, reading.force_S)
    with pytest.raises(ConfigError, match="c must be 3 values"):
        FTCalibration(c=[1.0, -1.0, 1.0], f0=F0, g=GT, tau0=TAU0)


def test_too_few_poses_bad_shapes_and_nan_are_rejected() -> None:
    f_exp, tau_exp = _poses(12)
    f_raw, tau_raw = _raw(f_exp, tau_exp)
    with pytest.raises(ConfigError, match=f"at least {MIN_FORCE_POSES} poses, got 6"):
        fit_force_calibration(f_raw[:6], f_exp[:6])
    with pytest.raises(ConfigError, match="shape"):
        fit_force_calibration(f_raw, f_exp[:10])
    with pytest.raises(ConfigError, match=r"\(N, 3\)"):
        fit_torque_calibration(tau_raw[:, :2], tau_exp[:, :2])
    bad = f_raw.copy()
    bad[4, 1] = np.nan
    with pytest.raises(ConfigError, match=r"f_raw holds NaN or inf \(rows \[4\]\)"):
        fit_force_calibration(bad, f_exp)
    with pytest.raises(ConfigError, match="method"):
        fit_force_calibration(f_raw, f_exp, method="ellipse")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="at least 3 poses"):
        fit_torque_calibration(tau_raw[:2], tau_exp[:2])


def test_degenerate_pose_sets_are_rejected() -> None:
    # Gravity on a cone about S's z axis: f_z never changes, so c_z and f0_z cannot be told apart.
    yaw = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    tilt = 0.6
    f_exp = (
        MASS
        * G
        * np.column_stack(
            [np.sin(tilt) * np.cos(yaw), np.sin(tilt) * np.sin(yaw), np.full(12, -np.cos(tilt))]
        )
    )
    f_raw = C * f_exp + F0
    for method in ("magnitude", "vector"):
        with pytest.raises(ConfigError, match="degenerate pose set"):
            fit_force_calibration(f_raw, f_exp, method=method)  # type: ignore[arg-type]
    # A centre of mass on the x axis gives tau_x = 0 in every pose.
    f_ok, _ = _poses(12)
    tau_exp = np.cross([0.05, 0.0, 0.0], f_ok)
    with pytest.raises(ConfigError, match="degenerate pose set: torque axis x"):
        fit_torque_calibration(tau_exp / GT, tau_exp)
