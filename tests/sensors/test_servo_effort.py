"""Servo torque from present current: the actuator's own law, current quantisation and noise,
the 30 Hz rate, saturation, names and refusals."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError, SensorError
from inhand.models.registry import get_hand
from inhand.models.servos import add_position_servo
from inhand.sensors.servo_effort import (
    XC330_CURRENT_RESOLUTION_A,
    XC330_TORQUE_CONSTANT_NM_PER_A,
    ServoEffortConfig,
    ServoEffortSensor,
)

ROBOT = get_hand("allegro")
MODEL = ROBOT.build_spec().compile()


def _ideal(**kw: object) -> ServoEffortConfig:
    return ServoEffortConfig(actuators=ROBOT.actuator_names, current_noise_std_a=0.0, **kw)  # type: ignore[arg-type]


def _random_state(data: mujoco.MjData, rng: np.random.Generator) -> None:
    lo, hi = np.array(ROBOT.lower), np.array(ROBOT.upper)
    data.qpos[:] = rng.uniform(lo, hi)
    data.qvel[:] = rng.normal(0.0, 0.5, MODEL.nv)
    data.ctrl[:] = np.clip(data.qpos + rng.normal(0.0, 0.03, MODEL.nu), lo, hi)


def test_the_ideal_torque_is_mujocos_actuator_force_and_kp_times_the_error() -> None:
    data, rng = mujoco.MjData(MODEL), np.random.default_rng(0)
    sensor = ServoEffortSensor(_ideal(), MODEL)
    for _ in range(20):
        _random_state(data, rng)
        mujoco.mj_forward(MODEL, data)
        tau, saturated = sensor.ideal_tau(data)
        np.testing.assert_allclose(tau, data.qfrc_actuator, atol=1e-12)
        kp_law = np.clip(10.0 * (data.ctrl - data.qpos), -0.7, 0.7)  # the Allegro: kp 10, 0.7 N m
        np.testing.assert_allclose(tau, kp_law, atol=1e-12)
        assert saturated == bool(np.any(np.abs(10.0 * (data.ctrl - data.qpos)) > 0.7))


def test_a_velocity_gain_enters_the_law() -> None:
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="link")
    body.add_joint(name="j", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.01, 0.02, 0], mass=0.05)
    add_position_servo(spec, "j", kp_nm_per_rad=3.0, kv_nms_per_rad=0.01)  # LEAP-like gains
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[0], data.qvel[0], data.ctrl[0] = 0.2, -1.5, 0.25
    mujoco.mj_forward(model, data)
    tau, saturated = ServoEffortSensor(
        ServoEffortConfig(actuators=("j",), current_noise_std_a=0.0, rate_hz=500.0), model
    ).ideal_tau(data)
    assert tau[0] == pytest.approx(3.0 * 0.05 + 0.01 * 1.5) and not saturated
    assert tau[0] == pytest.approx(data.qfrc_actuator[0])


def test_the_reading_is_quantised_to_the_current_register_step() -> None:
    data, rng = mujoco.MjData(MODEL), np.random.default_rng(1)
    _random_state(data, rng)
    sensor = ServoEffortSensor(_ideal(), MODEL)
    r = sensor.read(data, rng)
    step = XC330_TORQUE_CONSTANT_NM_PER_A * XC330_CURRENT_RESOLUTION_A  # 0.52 mN m
    assert step == pytest.approx(0.93 / 1.80 * 1e-3)
    ideal, _ = sensor.ideal_tau(data)
    assert r.valid and r.names == ROBOT.joint_names
    assert np.max(np.abs(r.tau - ideal)) <= step / 2 + 1e-12
    np.testing.assert_allclose(r.tau / step, np.round(r.tau / step), atol=1e-9)
    assert not np.array_equal(r.tau, ideal)


def test_current_noise_has_its_std_in_torque() -> None:
    data, rng = mujoco.MjData(MODEL), np.random.default_rng(2)
    _random_state(data, rng)
    cfg = ServoEffortConfig(actuators=ROBOT.actuator_names, current_noise_std_a=0.01, rate_hz=500)
    sensor = ServoEffortSensor(cfg, MODEL)
    ideal, _ = sensor.ideal_tau(data)
    taus = []
    for k in range(4000):
        data.time = k * MODEL.opt.timestep
        taus.append(sensor.read(data, rng).tau - ideal)
    std = np.std(taus, axis=0)
    assert np.all(np.abs(std / (0.01 * XC330_TORQUE_CONSTANT_NM_PER_A) - 1.0) < 0.1)


def test_the_default_rate_is_30_hz_and_the_first_reading_waits() -> None:
    data = mujoco.MjData(MODEL)
    sensor = ServoEffortSensor(_ideal(delay_s=0.004), MODEL)
    assert sensor.config.rate_hz == 30.0
    rng, stamps = np.random.default_rng(3), set()
    first = sensor.read(data, rng)
    assert not first.valid and np.all(first.tau == 0.0)
    for k in range(1, 500):  # 1 s at 2 ms
        data.time = k * MODEL.opt.timestep
        r = sensor.read(data, rng)
        if r.valid:
            stamps.add(round(r.t, 6))
    assert len(stamps) == 30
    assert np.allclose(np.diff(sorted(stamps)), 1 / 30, atol=MODEL.opt.timestep)


def test_unknown_actuators_non_servos_and_bad_configs_are_refused() -> None:
    with pytest.raises(SensorError, match="index_j9"):
        ServoEffortSensor(ServoEffortConfig(actuators=("index_j9",)), MODEL)
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="link")
    body.add_joint(name="j", type=mujoco.mjtJoint.mjJNT_HINGE)
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], mass=0.05)
    spec.add_actuator(name="motor", target="j", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    with pytest.raises(SensorError, match="not a position servo"):
        ServoEffortSensor(ServoEffortConfig(actuators=("motor",)), spec.compile())
    with pytest.raises(SensorError, match="exceeds the physics rate"):
        ServoEffortSensor(_ideal(rate_hz=1000.0), MODEL)
    with pytest.raises(ConfigError, match="unique"):
        ServoEffortConfig(actuators=("a", "a"))
    with pytest.raises(ConfigError, match="current_noise_std_a"):
        ServoEffortConfig(actuators=("a",), current_noise_std_a=-1.0)
    with pytest.raises(ConfigError, match="torque_constant"):
        ServoEffortConfig(actuators=("a",), torque_constant_nm_per_a=0.0)
