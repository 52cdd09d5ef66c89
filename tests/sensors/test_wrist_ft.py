"""Wrist F/T sensor: the sign with known loads, inertia compensation, errors, noise, timing."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError, SensorError
from inhand.sensors.readings import Wrench
from inhand.sensors.stages import CorrelatedGaussianNoise
from inhand.sensors.wrist_ft import (
    PAPER_COVARIANCE_HAND1,
    PAPER_COVARIANCE_HAND2,
    PAPER_HAND2,
    GainBias,
    WristFTConfig,
    WristFTSensor,
    expand_planar_covariance,
    paper_ft_config,
    planar_wrench,
)

G = 9.81
ZERO_COV = np.zeros((6, 6))
_G = mujoco.mjtGeom
QUAT_FLANGE = np.array([0.9, 0.3, -0.2, 0.1]) / np.linalg.norm([0.9, 0.3, -0.2, 0.1])
P_S_COM = np.array([0.05, 0.02, -0.03])  # the load's centre of mass in S


def _ideal(site: str = "ft", **kw: object) -> WristFTConfig:
    return WristFTConfig(name="ft", site=site, covariance=ZERO_COV, delay_s=0.0, **kw)  # type: ignore[arg-type]


def _hanging_mass(mass: float = 0.5, *, with_mj_sensors: bool = True) -> mujoco.MjModel:
    """A mocap flange, tilted, carrying a welded load body with the site S at its origin."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = 0.001
    flange = spec.worldbody.add_body(name="flange", mocap=True, pos=[0, 0, 0.5], quat=QUAT_FLANGE)
    flange.add_geom(type=_G.mjGEOM_BOX, size=[0.02] * 3, contype=0, conaffinity=0)
    load = flange.add_body(name="load", pos=[0.0, 0.0, -0.02], quat=[0.8, -0.1, 0.5, 0.3])
    load.add_site(name="ft")
    load.add_geom(
        type=_G.mjGEOM_BOX, size=[0.02] * 3, pos=P_S_COM, mass=mass, contype=0, conaffinity=0
    )
    spec.worldbody.add_site(name="world_site")
    if with_mj_sensors:
        for kind, name in (
            (mujoco.mjtSensor.mjSENS_FORCE, "f"),
            (mujoco.mjtSensor.mjSENS_TORQUE, "t"),
        ):
            spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname="ft")
    return spec.compile()


def _R_WS(data: mujoco.MjData, model: mujoco.MjModel, site: str = "ft") -> np.ndarray:
    return np.asarray(data.site_xmat[model.site(site).id]).reshape(3, 3)


def test_a_hanging_mass_reads_its_weight_in_S_opposite_to_mujocos_sensors() -> None:
    mass = 0.5
    model = _hanging_mass(mass)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    sensor = WristFTSensor(_ideal(), model)
    reading = sensor.read(data, np.random.default_rng(0))
    assert reading.valid and reading.frame == "ft"
    R_WS = _R_WS(data, model)
    f_expected_S = R_WS.T @ np.array([0.0, 0.0, -mass * G])  # the load's weight, pointing down
    tau_expected_S = np.cross(P_S_COM, f_expected_S)
    w = sensor.ideal_wrench_S(data)
    np.testing.assert_allclose(w[:3], f_expected_S, atol=1e-9)
    np.testing.assert_allclose(w[3:], tau_expected_S, atol=1e-9)
    half_n, half_nm = 0.5 * sensor.config.resolution_n[0], 0.5 * sensor.config.resolution_nm[0]
    np.testing.assert_allclose(reading.force_S, f_expected_S, atol=half_n + 1e-12)
    np.testing.assert_allclose(reading.torque_S, tau_expected_S, atol=half_nm + 1e-12)
    # The world-frame force points down: the load pulls the sensor's tool side towards the ground.
    assert (R_WS @ w[:3])[2] == pytest.approx(-mass * G)
    np.testing.assert_allclose(w[:3], -data.sensor("f").data, atol=1e-9)
    np.testing.assert_allclose(w[3:], -data.sensor("t").data, atol=1e-9)


def test_compensation_removes_the_hand_weight_and_keeps_an_applied_force() -> None:
    model = _hanging_mass(with_mj_sensors=False)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    sensor = WristFTSensor(_ideal(compensate_inertia=True), model)
    np.testing.assert_allclose(sensor.ideal_wrench_S(data), np.zeros(6), atol=1e-9)
    F_W = np.array([1.0, -2.0, 3.0])  # applied at the load's centre of mass (xfrc_applied)
    data.xfrc_applied[model.body("load").id, :3] = F_W
    mujoco.mj_forward(model, data)
    R_WS = _R_WS(data, model)
    w = sensor.ideal_wrench_S(data)
    np.testing.assert_allclose(w[:3], R_WS.T @ F_W, atol=1e-9)
    np.testing.assert_allclose(w[3:], np.cross(P_S_COM, R_WS.T @ F_W), atol=1e-9)
    np.testing.assert_allclose(sensor.external_wrench_S(data), w, atol=1e-12)
    raw = WristFTSensor(_ideal(), model).ideal_wrench_S(data)  # weight + applied force
    f_weight_S = R_WS.T @ np.array([0.0, 0.0, -0.5 * G])
    np.testing.assert_allclose(raw[:3], R_WS.T @ F_W + f_weight_S, atol=1e-9)


def _swinging_hand() -> mujoco.MjModel:
    """An arm on a hinge with a disc hand welded at its end (sensor S at the wrist)."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = 0.001
    arm = spec.worldbody.add_body(name="arm", pos=[0, 0, 1.0])
    arm.add_joint(name="shoulder", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
    arm.add_geom(type=_G.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0.3, 0, 0], size=[0.01, 0, 0], mass=0.3)
    hand = arm.add_body(name="hand", pos=[0.3, 0, 0], quat=[0.7071, 0.7071, 0, 0])
    hand.add_site(name="wrist")
    hand.add_geom(type=_G.mjGEOM_CYLINDER, size=[0.05, 0.01, 0], pos=[0.06, 0, 0], mass=0.2)
    for kind, name in ((mujoco.mjtSensor.mjSENS_FORCE, "f"), (mujoco.mjtSensor.mjSENS_TORQUE, "t")):
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname="wrist")
    return spec.compile()


def test_a_swinging_hand_with_nothing_touching_it_reads_zero_only_when_compensated() -> None:
    model = _swinging_hand()
    data = mujoco.MjData(model)
    data.qvel[0] = 3.0
    raw = WristFTSensor(_ideal(site="wrist"), model)
    comp = WristFTSensor(_ideal(site="wrist", compensate_inertia=True), model)
    for _ in range(150):
        mujoco.mj_step(model, data)
    w_raw, w_comp = raw.ideal_wrench_S(data), comp.ideal_wrench_S(data)
    np.testing.assert_allclose(w_comp, np.zeros(6), atol=1e-9)
    # Uncompensated: weight plus centripetal/tangential inertia, not the static weight alone.
    assert np.linalg.norm(w_raw[:3]) > 0.2 * G * 1.2
    np.testing.assert_allclose(w_raw[:3], -data.sensor("f").data, atol=1e-9)
    np.testing.assert_allclose(w_raw[3:], -data.sensor("t").data, atol=1e-9)


def test_an_object_resting_on_the_hand_reads_its_weight_through_the_contact() -> None:
    mass = 0.2
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = 0.001
    flange = spec.worldbody.add_body(name="flange", mocap=True, pos=[0, 0, 0.3])
    hand = flange.add_body(name="hand")
    hand.add_site(name="ft")  # S = world axes, origin at the plate's centre
    hand.add_geom(type=_G.mjGEOM_BOX, size=[0.05, 0.05, 0.01], mass=0.3)
    box = spec.worldbody.add_body(name="box", pos=[0.01, 0.0, 0.3 + 0.01 + 0.02])
    box.add_freejoint()
    box.add_geom(type=_G.mjGEOM_BOX, size=[0.02] * 3, mass=mass)
    model = spec.compile()
    data = mujoco.MjData(model)
    for _ in range(1000):
        mujoco.mj_step(model, data)
    w = WristFTSensor(_ideal(compensate_inertia=True), model).ideal_wrench_S(data)
    np.testing.assert_allclose(w[:3], [0.0, 0.0, -mass * G], atol=2e-3 * mass * G)
    # The box's weight acts 1 cm along +x from S: tau = (0.01, 0, 0) x (0, 0, -m g)
    np.testing.assert_allclose(w[3:], [0.0, 0.01 * mass * G, 0.0], atol=0.05 * 0.01 * mass * G)


def test_gain_and_bias_follow_the_papers_model() -> None:
    c, f0 = (1.05, 0.95, 1.1), (0.2, -0.3, 0.1)
    g, tau0 = (0.9, 1.08, 1.02), (0.004, -0.006, 0.002)
    model = _hanging_mass(with_mj_sensors=False)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    ideal = WristFTSensor(_ideal(), model).ideal_wrench_S(data)
    cfg = _ideal(force_gain=c, force_bias_n=f0, torque_gain=g, torque_bias_nm=tau0)
    reading = WristFTSensor(cfg, model).read(data, np.random.default_rng(0))
    res_n, res_nm = cfg.resolution_n[0], cfg.resolution_nm[0]
    np.testing.assert_allclose(reading.force_S, np.multiply(c, ideal[:3]) + f0, atol=res_n)
    # Eq. A4: the true torque is tau0 + g * reported
    np.testing.assert_allclose(tau0 + np.multiply(g, reading.torque_S), ideal[3:], atol=2 * res_nm)
    np.testing.assert_allclose(GainBias(c, f0, g, tau0)(ideal)[:3], np.multiply(c, ideal[:3]) + f0)


def test_readings_are_quantised_and_saturate_at_the_range() -> None:
    model = _hanging_mass(mass=20.0, with_mj_sensors=False)  # 196 N: beyond the 80 N x/y range
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cfg = dataclasses.replace(PAPER_HAND2, site="ft", delay_s=0.0)
    reading = WristFTSensor(cfg, model).read(data, np.random.default_rng(1))
    assert reading.saturated
    assert np.all(np.abs(reading.force_S) <= np.array(cfg.range_n) + 1e-12)
    counts = reading.force_S / np.array(cfg.resolution_n)
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    light = _hanging_mass(mass=0.5, with_mj_sensors=False)
    d2 = mujoco.MjData(light)
    mujoco.mj_forward(light, d2)
    assert not WristFTSensor(cfg, light).read(d2, np.random.default_rng(1)).saturated


def test_noise_has_the_papers_covariance_and_the_delay_holds_samples_back() -> None:
    model = _hanging_mass(with_mj_sensors=False)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cfg = paper_ft_config(2, name="ft", site="ft", delay_s=0.002)
    sensor = WristFTSensor(cfg, model)
    rng = np.random.default_rng(7)
    first = sensor.read(data, rng)
    assert not first.valid and np.all(first.force_S == 0.0)
    samples = []
    data.time = 0.001
    assert not sensor.read(data, rng).valid  # 1 ms after the first sample: still in transit
    for k in range(2, 6002):
        data.time = k * 0.001
        r = sensor.read(data, rng)
        assert r.valid and r.t == pytest.approx(data.time - 0.002, abs=1e-9)
        samples.append(np.concatenate([r.force_S, r.torque_S]))
    cov = np.cov(np.array(samples).T)
    planar = cov[np.ix_([0, 1, 5], [0, 1, 5])]
    std_ratio = np.sqrt(np.diag(planar) / np.diag(PAPER_COVARIANCE_HAND2))
    np.testing.assert_allclose(std_ratio, 1.0, atol=0.05)  # 6000 samples: std within ~2 %
    corr = planar[0, 1] / np.sqrt(planar[0, 0] * planar[1, 1])
    corr_paper = PAPER_COVARIANCE_HAND2[0, 1] / np.sqrt(
        PAPER_COVARIANCE_HAND2[0, 0] * PAPER_COVARIANCE_HAND2[1, 1]
    )
    assert corr == pytest.approx(corr_paper, abs=0.05)


def test_paper_presets_match_table_a1_and_scale_with_noise_scale() -> None:
    table_a1 = {1: (0.0034393, 0.0057792, 4.3925e-5), 2: (0.019268, 0.01733, 0.00026706)}
    for hand, stds in table_a1.items():
        cov = paper_ft_config(hand, name="a", site="b").covariance_matrix
        np.testing.assert_allclose(np.sqrt(np.diag(cov)[[0, 1, 5]]), stds, rtol=1e-3)
        scaled = paper_ft_config(hand, name="a", site="b", noise_scale=3.0).covariance_matrix
        np.testing.assert_allclose(scaled, 9.0 * cov)
    # hand 1's smallest std is above one quantiser count, so the noise dithers the quantiser
    cfg = paper_ft_config(1, name="a", site="b")
    assert cfg.resolution_nm[2] < 4.3925e-5 and cfg.resolution_n[0] < 0.0034393
    with pytest.raises(ConfigError, match="hand must be 1 or 2"):
        paper_ft_config(3, name="a", site="b")
    full = expand_planar_covariance(PAPER_COVARIANCE_HAND1)
    assert full[0, 5] == PAPER_COVARIANCE_HAND1[0, 2] and full[2, 5] == 0.0


def test_planar_wrench_is_fx_fy_tz() -> None:
    w = Wrench(t=0.0, force_S=np.array([1.0, 2.0, 3.0]), torque_S=np.array([4.0, 5.0, 6.0]))
    f_H, tau_H = planar_wrench(w)
    np.testing.assert_array_equal(f_H, [1.0, 2.0])
    assert tau_H == 6.0
    with pytest.raises(SensorError, match="not valid"):
        planar_wrench(dataclasses.replace(w, valid=False))


def test_correlated_noise_stage_validates_and_handles_a_singular_covariance() -> None:
    with pytest.raises(ConfigError, match="symmetric"):
        CorrelatedGaussianNoise(np.array([[1.0, 0.5], [0.0, 1.0]]))
    with pytest.raises(ConfigError, match="positive semi-definite"):
        CorrelatedGaussianNoise(np.array([[1.0, 2.0], [2.0, 1.0]]))
    singular = CorrelatedGaussianNoise(np.array([[1.0, 1.0], [1.0, 1.0]]))
    x = np.array([singular(np.zeros(2), np.random.default_rng(s)) for s in range(200)])
    np.testing.assert_allclose(x[:, 0], x[:, 1], atol=1e-6)  # perfectly correlated
    assert np.std(x[:, 0]) == pytest.approx(1.0, abs=0.15)


def test_bad_configs_and_models_are_rejected_with_names() -> None:
    with pytest.raises(ConfigError, match="covariance"):
        WristFTConfig(name="a", site="b", covariance=np.eye(4))
    with pytest.raises(ConfigError, match="force_gain"):
        WristFTConfig(name="a", site="b", force_gain=(1.0, 0.0, 1.0))
    with pytest.raises(ConfigError, match="torque_bias_nm"):
        WristFTConfig(name="a", site="b", torque_bias_nm=(0.0, float("nan"), 0.0))
    with pytest.raises(ConfigError, match="name"):
        WristFTConfig(name="", site="b")
    model = _hanging_mass(with_mj_sensors=False)
    with pytest.raises(SensorError, match=r"no site named 'fx'.*similar: ft"):
        WristFTSensor(_ideal(site="fx"), model)
    with pytest.raises(SensorError, match="world body"):
        WristFTSensor(_ideal(site="world_site"), model)
    with pytest.raises(SensorError, match="exceeds the physics rate"):
        WristFTSensor(_ideal(rate_hz=2000.0), model)
