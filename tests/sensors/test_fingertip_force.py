"""Fingertip force sensor: contact-force sign, frame, cones, timing, saturation, names."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError, SensorError
from inhand.sensors.fingertip_force import (
    FingertipForceConfig,
    FingertipForceSensor,
    _active_contact_forces,
)
from inhand.sensors.stages import Sample
from inhand.spatial.rotations import axis_angle_to_matrix, matrix_to_quat, normalize_axis

G = 9.81
R_TIP = 0.0137
CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}
_G = mujoco.mjtGeom


def _spec(cone: mujoco.mjtCone, *, gravity: bool = True) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = 0.001
    spec.option.cone = cone
    if not gravity:
        spec.option.gravity = [0.0, 0.0, 0.0]
    return spec


def _settle(model: mujoco.MjModel, data: mujoco.MjData, seconds: float = 1.0) -> None:
    for _ in range(round(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)


def _ideal(name: str = "index_force", **kw: object) -> FingertipForceConfig:
    return FingertipForceConfig(
        name=name, geom="index_tip", site="index_tip", noise_std_n=0.0, **kw
    )  # type: ignore[arg-type]


def _box_on_tip(cone: mujoco.mjtCone, *, mass_kg: float, gap_m: float) -> mujoco.MjModel:
    """A fixed sensor sphere (site z up) with a box on a vertical slide ``gap_m`` above it."""
    spec = _spec(cone)
    tip = spec.worldbody.add_body(name="finger", pos=[0.0, 0.0, 0.1])
    tip.add_geom(name="index_tip", type=_G.mjGEOM_SPHERE, size=[R_TIP, 0, 0])
    tip.add_site(name="index_tip")  # z up
    obj = spec.worldbody.add_body(name="obj", pos=[0.0, 0.0, 0.1 + R_TIP + gap_m])
    obj.add_joint(name="z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
    obj.add_geom(type=_G.mjGEOM_BOX, size=[0.02, 0.02, 0.02], mass=mass_kg)
    return spec.compile()


@pytest.mark.parametrize("cone", CONES.values(), ids=CONES.keys())
def test_box_on_upward_sphere_sensor_reads_its_weight(cone: mujoco.mjtCone) -> None:
    """Sensor sphere is geom1 of the contact (sphere < box): force on it = -frame^T f."""
    mass = 0.137
    model = _box_on_tip(cone, mass_kg=mass, gap_m=0.02)
    data = mujoco.MjData(model)
    sensor = FingertipForceSensor(_ideal(), model)
    _settle(model, data)
    assert data.ncon == 1 and data.contact[0].geom1 == sensor.geom_id
    f_W = sensor.ideal_force_W(data)
    assert f_W[2] == pytest.approx(-mass * G, rel=0.02)
    assert np.linalg.norm(f_W[:2]) < 1e-6
    rng = np.random.default_rng(0)
    assert not sensor.read(data, rng).valid  # sampled now, delivered after the 1 ms delay
    data.time += 0.001
    reading = sensor.read(data, rng)
    assert reading.valid and not reading.saturated
    assert reading.force_S[2] == pytest.approx(-mass * G, rel=0.02)
    assert reading.frame == "index_tip"


@pytest.mark.parametrize("cone", CONES.values(), ids=CONES.keys())
def test_sphere_on_upward_box_sensor_reads_its_weight(cone: mujoco.mjtCone) -> None:
    """Sensor box is geom2 of the contact (sphere < box): force on it = +frame^T f."""
    mass = 0.05
    spec = _spec(cone)
    pad = spec.worldbody.add_body(name="finger")
    pad.add_geom(name="index_tip", type=_G.mjGEOM_BOX, size=[0.03, 0.03, 0.01])
    pad.add_site(name="index_tip", pos=[0, 0, 0.01])
    ball = spec.worldbody.add_body(name="ball", pos=[0.0, 0.0, 0.01 + 0.015])
    ball.add_freejoint()
    ball.add_geom(type=_G.mjGEOM_SPHERE, size=[0.015, 0, 0], mass=mass)
    model = spec.compile()
    data = mujoco.MjData(model)
    sensor = FingertipForceSensor(_ideal(), model)
    _settle(model, data)
    assert data.ncon == 1 and data.contact[0].geom2 == sensor.geom_id
    f_W = sensor.ideal_force_W(data)
    assert f_W[2] == pytest.approx(-mass * G, rel=0.02)
    assert np.linalg.norm(f_W[:2]) < 1e-6


@pytest.mark.parametrize("cone", CONES.values(), ids=CONES.keys())
def test_friction_and_several_contacts_on_an_incline_sum_to_the_weight(
    cone: mujoco.mjtCone,
) -> None:
    """A box held by friction on a 20 deg tilted sensor pad: normal + friction = -m g."""
    mass, tilt = 0.08, math.radians(20.0)
    R_WS = axis_angle_to_matrix([1.0, 0.0, 0.0], tilt)
    spec = _spec(cone)
    pad = spec.worldbody.add_body(name="finger", quat=matrix_to_quat(R_WS))
    pad.add_geom(name="index_tip", type=_G.mjGEOM_BOX, size=[0.05, 0.05, 0.01], friction=[1, 0, 0])
    pad.add_site(name="index_tip")
    obj = spec.worldbody.add_body(pos=R_WS @ [0.0, 0.0, 0.025], quat=matrix_to_quat(R_WS))
    obj.add_freejoint()
    obj.add_geom(type=_G.mjGEOM_BOX, size=[0.015] * 3, mass=mass, friction=[1, 0, 0])
    model = spec.compile()
    data = mujoco.MjData(model)
    sensor = FingertipForceSensor(_ideal(), model)
    _settle(model, data)
    assert data.ncon >= 3
    assert np.linalg.norm(data.qvel) < 1e-2  # held by friction (pyramidal cones creep ~2 mm/s)
    assert np.allclose(sensor.ideal_force_W(data), [0.0, 0.0, -mass * G], atol=0.02 * mass * G)
    f_S = sensor.ideal_force_S(data)  # normal along -z_S, friction along -y_S (uphill is +y_S)
    expected_S = mass * G * np.array([0.0, -math.sin(tilt), -math.cos(tilt)])
    assert np.allclose(f_S, expected_S, atol=0.02 * mass * G)


@pytest.mark.parametrize("cone", CONES.values(), ids=CONES.keys())
def test_sideways_push_reads_direction_in_rotated_site_frame(cone: mujoco.mjtCone) -> None:
    push_n = 3.0
    d = normalize_axis([1.0, 2.0, -0.5])  # from the tip centre towards the pushing ball
    R_WS = axis_angle_to_matrix([0.3, -1.0, 0.4], 2.1)
    spec = _spec(cone, gravity=False)
    finger = spec.worldbody.add_body(name="finger", pos=[0.0, 0.0, 0.2])
    finger.add_geom(name="index_tip", type=_G.mjGEOM_SPHERE, size=[R_TIP, 0, 0])
    finger.add_site(name="index_tip", quat=matrix_to_quat(R_WS))
    ball = spec.worldbody.add_body(name="ball", pos=(np.array([0, 0, 0.2]) + d * (R_TIP + 0.012)))
    ball.add_joint(name="push", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=d)
    ball.add_geom(type=_G.mjGEOM_SPHERE, size=[0.012, 0, 0], mass=0.05)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qfrc_applied[0] = -push_n  # pushes the ball towards the tip
    sensor = FingertipForceSensor(_ideal(), model)
    _settle(model, data)
    expected_S = R_WS.T @ (-push_n * d)  # the ball pushes the tip away from itself
    f_S = sensor.ideal_force_S(data)
    assert np.allclose(f_S, expected_S, atol=0.02 * push_n)
    assert np.allclose(sensor.ideal_force_W(data), -push_n * d, atol=0.02 * push_n)


def test_no_contact_reads_zero_and_noise_has_configured_std() -> None:
    spec = _spec(mujoco.mjtCone.mjCONE_PYRAMIDAL)
    spec.worldbody.add_geom(name="index_tip", type=_G.mjGEOM_SPHERE, size=[R_TIP, 0, 0])
    spec.worldbody.add_site(name="index_tip")
    model = spec.compile()
    data = mujoco.MjData(model)
    cfg = FingertipForceConfig(name="f", geom="index_tip", site="index_tip", delay_s=0.0)
    sensor = FingertipForceSensor(cfg, model)
    mujoco.mj_forward(model, data)
    assert np.array_equal(sensor.ideal_force_W(data), np.zeros(3))
    rng = np.random.default_rng(3)
    samples = []
    for k in range(5000):
        data.time = k * 0.001
        samples.append(sensor.read(data, rng).force_S)
    std = np.array(samples).std(axis=0)
    assert np.all(np.abs(std / cfg.noise_std_n - 1.0) < 0.1)
    assert np.allclose(
        np.array(samples) / cfg.resolution_n,
        np.round(np.array(samples) / cfg.resolution_n),
        atol=1e-6,
    )


def _resting_box(**cfg: object) -> tuple[mujoco.MjModel, mujoco.MjData, FingertipForceSensor]:
    spec = _spec(mujoco.mjtCone.mjCONE_ELLIPTIC)
    spec.worldbody.add_geom(name="index_tip", type=_G.mjGEOM_SPHERE, size=[R_TIP, 0, 0])
    spec.worldbody.add_site(name="index_tip")
    obj = spec.worldbody.add_body(pos=[0.0, 0.0, R_TIP + 0.02])
    obj.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
    obj.add_geom(type=_G.mjGEOM_BOX, size=[0.02] * 3, mass=0.1)
    model = spec.compile()
    data = mujoco.MjData(model)
    _settle(model, data, 0.5)
    return model, data, FingertipForceSensor(_ideal(**cfg), model)


def test_rate_and_delay_of_readings() -> None:
    model, data, sensor = _resting_box(rate_hz=250.0, delay_s=0.006)
    rng = np.random.default_rng(0)
    t0 = data.time
    readings = []
    for _ in range(30):
        readings.append(sensor.read(data, rng))
        mujoco.mj_step(model, data)
    ages = [(r.valid, round((t0 + k * 0.001 - r.t) * 1e3)) for k, r in enumerate(readings)]
    assert all(not v for v, _ in ages[:6]), "valid before the first sample is delivered"
    assert all(v for v, _ in ages[6:])
    assert [a for _, a in ages[6:14]] == [6, 7, 8, 9, 6, 7, 8, 9]  # 4 ms period, 6 ms delay
    assert all(r.force_S[2] == pytest.approx(-0.981, rel=0.02) for r in readings[6:])
    invalid = readings[0]
    assert np.array_equal(invalid.force_S, np.zeros(3)) and invalid.t == pytest.approx(t0)


def test_saturation_is_flagged_and_clipped() -> None:
    _, data, sensor = _resting_box(range_n=(1.0, 1.0, 0.5), delay_s=0.0)
    r = sensor.read(data, np.random.default_rng(0))
    assert r.valid and r.saturated
    assert r.force_S[2] == pytest.approx(-0.5)


def test_rate_above_physics_rate_is_refused() -> None:
    spec = _spec(mujoco.mjtCone.mjCONE_PYRAMIDAL)
    spec.option.timestep = 0.002
    spec.worldbody.add_geom(name="index_tip", type=_G.mjGEOM_SPHERE, size=[R_TIP, 0, 0])
    spec.worldbody.add_site(name="index_tip")
    model = spec.compile()
    with pytest.raises(SensorError, match=r"rate_hz 1000 exceeds the physics rate 500"):
        FingertipForceSensor(_ideal(), model)
    FingertipForceSensor(_ideal(rate_hz=500.0), model)


def test_unknown_names_list_similar_ones() -> None:
    spec = _spec(mujoco.mjtCone.mjCONE_PYRAMIDAL)
    spec.worldbody.add_geom(name="index_tip", type=_G.mjGEOM_SPHERE, size=[R_TIP, 0, 0])
    spec.worldbody.add_geom(name="thumb_tip", type=_G.mjGEOM_SPHERE, size=[R_TIP, 0, 0])
    spec.worldbody.add_site(name="index_tip")
    model = spec.compile()
    cfg = FingertipForceConfig(name="f", geom="index_tp", site="index_tip")
    with pytest.raises(SensorError, match=r"'index_tp'.*similar: index_tip"):
        FingertipForceSensor(cfg, model)
    cfg = FingertipForceConfig(name="f", geom="index_tip", site="middle_tip")
    with pytest.raises(SensorError, match=r"site.*'middle_tip'.*index_tip"):
        FingertipForceSensor(cfg, model)


@pytest.mark.parametrize(
    ("kw", "pattern"),
    [
        ({"noise_std_n": -0.1}, r"noise_std_n.*-0.1"),
        ({"resolution_n": 0.0}, r"resolution_n.*0.0"),
        ({"range_n": (1.0, 1.0)}, r"range_n.*\(1.0, 1.0\)"),
        ({"rate_hz": 0.0}, r"rate_hz.*0.0"),
        ({"delay_s": -1.0}, r"delay_s.*-1.0"),
        ({"geom": ""}, r"geom"),
    ],
)
def test_config_validation(kw: dict[str, object], pattern: str) -> None:
    base: dict[str, object] = {"name": "f", "geom": "g", "site": "s"}
    with pytest.raises(ConfigError, match=pattern):
        FingertipForceConfig(**(base | kw))  # type: ignore[arg-type]


def test_defaults_are_omd20_like() -> None:
    cfg = FingertipForceConfig(name="f", geom="g", site="s")
    assert cfg.range_n == (10.0, 10.0, 40.0)
    assert 0.01 <= cfg.noise_std_n <= 0.05
    assert cfg.rate_hz == 1000.0
    assert math.isclose(cfg.resolution_n, 0.0025)


def test_a_reading_is_made_once_per_sample_and_cannot_be_changed() -> None:
    """Between two samples every physics step gets the same (read-only) reading; the next
    sample brings a new one with the sensor's new value (issue 13: sensors at their rate)."""
    model = _box_on_tip(CONES["elliptic"], mass_kg=0.1, gap_m=0.001)
    data = mujoco.MjData(model)
    sensor = FingertipForceSensor(_ideal(rate_hz=250.0, delay_s=0.0), model)  # every 4th step
    rng = np.random.default_rng(0)
    readings = []
    for _ in range(12):
        mujoco.mj_step(model, data)
        readings.append(sensor.read(data, rng))
    distinct = {id(r) for r in readings}
    assert len(distinct) == 3  # samples at steps 1, 5, 9
    assert readings[1] is readings[0] and readings[4] is not readings[3]
    assert readings[8].t > readings[4].t > readings[0].t
    assert not np.array_equal(readings[0].force_S, readings[4].force_S)  # the box settles
    with pytest.raises(ValueError):
        readings[0].force_S[0] = 1.0


def test_the_shared_contact_pass_follows_a_new_state_at_the_same_time() -> None:
    """The sensors share one pass over the contacts per state: a forward pass of another state
    at the same time (a teleport) must not return the old forces."""
    model = _box_on_tip(CONES["elliptic"], mass_kg=0.2, gap_m=0.02)
    data = mujoco.MjData(model)
    sensor = FingertipForceSensor(_ideal(), model)
    _settle(model, data)
    resting = sensor.ideal_force_W(data)
    assert resting[2] == pytest.approx(-0.2 * G, rel=0.02)
    data.qpos[0] += 0.01  # lift the box off the tip, same time
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(sensor.ideal_force_W(data), 0.0, atol=1e-9)


def _stage_sample(sensor: FingertipForceSensor, data: mujoco.MjData, rng: np.random.Generator):
    """The reference sample: the ideal force through the numpy stages."""
    return sensor._saturate(sensor._quantize(sensor._noise(sensor.ideal_force_S(data), rng)))


@pytest.mark.parametrize("noise_std_n", [0.0, 0.02, 0.3])
def test_the_float_sample_equals_the_stage_pipeline(noise_std_n) -> None:
    """Issue 13: the per-sample float path (force, frame, noise, quantiser, saturation) gives
    the stages' numbers and draws the same noise; a 0.2 N range saturates the heavy box."""
    model = _box_on_tip(mujoco.mjtCone.mjCONE_PYRAMIDAL, mass_kg=0.137, gap_m=0.0)
    data = mujoco.MjData(model)
    _settle(model, data, 0.3)
    for range_n in ((10.0, 10.0, 40.0), (0.2, 0.2, 0.2)):
        config = FingertipForceConfig(name="index_force", geom="index_tip", site="index_tip",
                                      noise_std_n=noise_std_n, range_n=range_n)  # fmt: skip
        sensor = FingertipForceSensor(config, model)
        for seed in range(20):
            data.qpos[0] = -1e-3 * seed  # a new contact state each time
            mujoco.mj_forward(model, data)
            fast, slow = np.random.default_rng(seed), np.random.default_rng(seed)
            f_fast, sat_fast = sensor._take(data, fast)
            f_slow, sat_slow = _stage_sample(sensor, data, slow)
            np.testing.assert_allclose(f_fast, f_slow, rtol=0, atol=1e-15)
            assert sat_fast == sat_slow == (range_n[2] < 1.0)
            assert fast.random() == slow.random()  # the same draws were made
            reading = sensor._make(Sample(0.0, (f_fast, sat_fast)))  # made when delivered
            np.testing.assert_array_equal(reading.force_S, f_fast)
            assert not reading.force_S.flags.writeable


@pytest.mark.parametrize("condim", [1, 3, 6])
@pytest.mark.parametrize("cone", CONES.values(), ids=CONES.keys())
def test_the_contact_pass_reads_what_mj_contact_force_returns(cone, condim) -> None:
    """Issue 13: the shared pass reads an elliptic (or frictionless) contact's force straight
    from efc_force; it must be mj_contactForce's bit for bit, turned into W as frame^T f."""
    spec = _spec(cone)
    spec.worldbody.add_body(name="finger", pos=[0.0, 0.0, 0.1]).add_geom(
        name="index_tip", type=_G.mjGEOM_SPHERE, size=[R_TIP, 0, 0], condim=condim
    )
    obj = spec.worldbody.add_body(name="obj", pos=[0.004, 0.0, 0.1 + R_TIP + 0.019])
    obj.add_freejoint()
    obj.add_geom(type=_G.mjGEOM_BOX, size=[0.02, 0.02, 0.02], mass=0.1, condim=condim)
    model = spec.compile()
    data = mujoco.MjData(model)
    c6, seen = np.zeros(6), 0
    for _ in range(300):
        mujoco.mj_step(model, data)
        want = []
        for i in range(data.ncon):
            con = data.contact[i]
            if con.efc_address < 0:
                continue
            mujoco.mj_contactForce(model, data, i, c6)
            want.append((int(con.geom1), int(con.geom2), tuple(con.frame.reshape(3, 3).T @ c6[:3])))
        got = _active_contact_forces(model, data)
        assert [(a, b) for a, b, _ in got] == [(a, b) for a, b, _ in want]
        for (_, _, f_got), (_, _, f_want) in zip(got, want, strict=True):
            np.testing.assert_allclose(f_got, f_want, rtol=0, atol=1e-15)
        seen += len(got)
    assert seen > 100  # the box rested (and rolled) on the tip
