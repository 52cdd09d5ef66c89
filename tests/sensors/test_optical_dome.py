"""The s4 optical dome: element layout, transduction, and the simulated sensor on a probe rig."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError, ModelError, SensorError
from inhand.models.sensor_domes import DomeGeometry, add_optical_dome
from inhand.sensors.optical_dome import (
    BilinearCurve,
    DomeLayout,
    DomeTransduction,
    OpticalDomeConfig,
    OpticalDomeSensor,
    direction_cosines_W,
)
from inhand.sim.dome_probe_rig import DOME_PREFIX, ProbeRig, ProbeRigConfig, build_probe_rig

LAYOUT = DomeLayout()


@pytest.fixture(scope="module")
def rig() -> ProbeRig:
    model = build_probe_rig(ProbeRigConfig())
    return ProbeRig(
        model, OpticalDomeSensor(OpticalDomeConfig(name="d", prefix=DOME_PREFIX), model)
    )


# --- layout -----------------------------------------------------------------------------------


def test_layout_has_41_elements_in_rings_1_8_16_16() -> None:
    assert LAYOUT.n_elements == 41
    assert np.bincount(LAYOUT.ring_of).tolist() == [1, 8, 16, 16]
    np.testing.assert_allclose(np.linalg.norm(LAYOUT.p_S, axis=1), LAYOUT.radius_m)
    assert np.all(LAYOUT.p_S[:, 2] > 0.0)  # every element on the upper hemisphere


def test_direction_cosines_follow_eq17() -> None:
    th, ph = LAYOUT.polar_rad, LAYOUT.azimuth_rad
    expected = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=1)
    np.testing.assert_allclose(LAYOUT.n_S, expected, atol=1e-15)
    # the pole element looks along z_S; a ring-3 element at 67.5 deg polar
    np.testing.assert_allclose(LAYOUT.n_S[0], [0.0, 0.0, 1.0])
    assert np.degrees(LAYOUT.polar_rad[25]) == pytest.approx(67.5)


def test_element_frames_are_right_handed_with_z_on_the_normal() -> None:
    R = LAYOUT.R_SK
    np.testing.assert_allclose(
        np.einsum("kji,kjl->kil", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    np.testing.assert_allclose(R[:, :, 2], LAYOUT.n_S, atol=1e-15)
    assert np.all(R[:, 0, 0] > 0.0)  # x_K is x_S projected, never flipped
    f = np.random.default_rng(1).normal(size=(41, 3))
    np.testing.assert_allclose(
        LAYOUT.from_element_frames(LAYOUT.to_element_frames(f)), f, atol=1e-12
    )


def test_direction_cosines_in_workspace_eq18() -> None:
    R_WS = Rotation.from_rotvec([0.3, -1.1, 0.7]).as_matrix()
    np.testing.assert_allclose(direction_cosines_W(LAYOUT, R_WS), LAYOUT.n_S @ R_WS.T, atol=1e-12)
    np.testing.assert_allclose(direction_cosines_W(LAYOUT, R_WS)[0], R_WS[:, 2], atol=1e-12)
    assert LAYOUT.nearest_element(LAYOUT.n_S).tolist() == list(range(41))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"ring_counts": (1, 8), "ring_polar_deg": (0.0,), "ring_phase_deg": (0.0,)},
        {"ring_counts": (2,), "ring_polar_deg": (0.0,), "ring_phase_deg": (0.0,)},
        {"ring_counts": (1, 8), "ring_polar_deg": (0.0, 95.0), "ring_phase_deg": (0.0, 0.0)},
        {"radius_m": -0.01},
    ],
)
def test_bad_layouts_are_refused(kwargs: dict) -> None:
    with pytest.raises(ConfigError):
        DomeLayout(**kwargs)


# --- transduction ----------------------------------------------------------------------------


def test_bilinear_curve_is_continuous_odd_and_inverts() -> None:
    c = BilinearCurve(x_knee=2.0, y_knee=1.0, slope_2=2.0)
    x = np.linspace(-6.0, 6.0, 241)
    np.testing.assert_allclose(c.inverse(c(x)), x, atol=1e-12)
    np.testing.assert_allclose(c(-x), -c(x))
    assert float(c(2.0)) == pytest.approx(1.0)
    assert float(c(2.0 + 1e-9)) == pytest.approx(1.0, abs=1e-8)  # continuous at the knee
    assert float(c(1.0)) == pytest.approx(0.5)  # slope 1 below: y_knee / x_knee
    assert float(c(3.0)) == pytest.approx(3.0)  # slope 2 above


def _noiseless() -> DomeTransduction:
    return DomeTransduction(grey_noise_std=0.0, centroid_noise_std_m=0.0)


def test_transduction_round_trip_within_quantisation() -> None:
    tr = _noiseless()
    f_K = np.zeros((41, 3))
    f_K[3] = [0.2, -0.7, -1.2]  # shear x, shear y, pressing along -z_K
    f_K[7] = [0.0, 0.05, -0.4]
    img = tr(f_K, np.random.default_rng(0))
    u_step_n = tr.centroid_resolution_m * 1.0 / 25e-6  # largest shear per centroid step
    np.testing.assert_allclose(img.normal_force_n[[3, 7]], [1.2, 0.4], atol=2e-4)
    np.testing.assert_allclose(img.shear_force_K[3], [0.2, -0.7], atol=u_step_n)
    np.testing.assert_allclose(img.shear_force_K[7], [0.0, 0.05], atol=u_step_n)
    assert img.grey_value[3] == pytest.approx(6000 + 0.7 * 3000, abs=1.0)  # g^-1, above the knee
    assert np.count_nonzero(img.grey_value) == 2
    assert not img.saturated.any()


def test_dark_threshold_and_saturation() -> None:
    tr = _noiseless()
    f_K = np.zeros((41, 3))
    f_K[0] = [0.1, 0.0, -0.005]  # 5 mN: below the dark threshold, and its shear goes with it
    f_K[1] = [2.0, 0.0, -4.0]  # beyond both ranges
    img = tr(f_K, np.random.default_rng(0))
    assert img.normal_force_n[0] == 0.0 and np.all(img.shear_force_K[0] == 0.0)
    assert img.normal_force_n[1] == pytest.approx(3.0)
    assert img.shear_force_K[1, 0] == pytest.approx(1.5)
    assert img.saturated.tolist() == [False, True] + [False] * 39


def test_noise_follows_the_calibration_slope() -> None:
    tr = DomeTransduction()
    f_K = np.zeros((41, 3))
    f_K[:, 2] = -1.0  # 1 N on every element: above the knee, 1/3000 N per grey level
    rng = np.random.default_rng(3)
    fn = np.array([tr(f_K, rng).normal_force_n for _ in range(100)]).ravel()
    assert fn.mean() == pytest.approx(1.0, abs=0.002)
    assert fn.std() == pytest.approx(40.0 / 3000.0, rel=0.1)


# --- the simulated sensor --------------------------------------------------------------------


def test_pressing_at_an_element_reconstructs_the_known_force(rig: ProbeRig) -> None:
    k = 12  # ring 2
    n, x = LAYOUT.n_S[k], LAYOUT.R_SK[k][:, 0]
    F = -1.4 * n + 0.4 * x
    r = rig.press(n, F, np.random.default_rng(0))
    assert r.reading.valid
    np.testing.assert_allclose(r.solver_force_S, F, atol=1e-3)  # settled: contact force = push
    np.testing.assert_allclose(r.ideal_element_forces_S.sum(axis=0), r.solver_force_S, atol=1e-9)
    fn = r.reading.normal_force_n
    assert int(np.argmax(fn)) == k and fn[k] > 0.9 * fn.sum()
    np.testing.assert_allclose(r.reading.element_force_S.sum(axis=0), F, atol=0.05)
    assert r.reading.shear_force_K[k, 0] == pytest.approx(0.4, abs=0.03)
    assert r.reading.element_force_S[k] @ n < 0.0  # pressing: along -n_k


def test_a_contact_with_no_lit_taxel_goes_to_the_nearest_element(rig: ProbeRig) -> None:
    sensor = rig.sensor
    rig.press(LAYOUT.n_S[30], -1.0 * LAYOUT.n_S[30], np.random.default_rng(0), hold_s=0.1)
    real = sensor.taxel_depths
    try:
        sensor.taxel_depths = lambda data: np.zeros(sensor.taxel_p_S.shape[0])  # type: ignore[method-assign]
        f = sensor.ideal_element_forces_S(rig.data)
    finally:
        sensor.taxel_depths = real  # type: ignore[method-assign]
    assert np.count_nonzero(np.linalg.norm(f, axis=1)) == 1
    np.testing.assert_allclose(f[30], sensor.ideal_force_S(rig.data), atol=1e-12)


def test_frames_come_at_30_hz_one_frame_late(rig: ProbeRig) -> None:
    m, d, sensor = rig.model, rig.data, rig.sensor
    mujoco.mj_resetData(m, d)
    sensor.reset()
    rng = np.random.default_rng(0)
    times, first_valid = set(), None
    for _ in range(200):
        mujoco.mj_forward(m, d)
        r = sensor.read(d, rng)
        if r.valid and first_valid is None:
            first_valid = float(d.time)
        if r.valid:
            times.add(round(r.t, 6))
        d.time += m.opt.timestep
    assert first_valid == pytest.approx(1.0 / 30.0, abs=1.01e-3)
    steps = np.diff(sorted(times))
    np.testing.assert_allclose(steps, 1.0 / 30.0, atol=1.01e-3)


def test_model_mismatches_are_reported() -> None:
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    add_optical_dome(
        spec, spec.worldbody.add_body(name="b"), prefix="t_", geometry=DomeGeometry(radius_m=0.01)
    )
    model = spec.compile()
    with pytest.raises(ModelError, match="radius"):
        OpticalDomeSensor(OpticalDomeConfig(name="d", prefix="t_"), model)
    with pytest.raises(SensorError, match="similar"):
        OpticalDomeSensor(OpticalDomeConfig(name="d", prefix="x_"), model)
    ok = OpticalDomeSensor(
        OpticalDomeConfig(name="d", prefix="t_", layout=DomeLayout(radius_m=0.01)), model
    )
    assert ok.taxel_p_S.shape == (625, 3)
    np.testing.assert_allclose(np.linalg.norm(ok.taxel_p_S, axis=1), 0.01, rtol=1e-5)
    assert ok.taxel_area.sum() == pytest.approx(2 * np.pi * 0.01**2, rel=0.05)  # a hemisphere
