"""Joint encoders: quantisation at the Allegro resolution, noise, timing, names."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError, SensorError
from inhand.sensors.joint_encoder import (
    ALLEGRO_ENCODER_RESOLUTION_RAD,
    JointEncoder,
    JointEncoderConfig,
)

NAMES = ("j0", "j1", "j2")


def _model(timestep: float = 0.001) -> mujoco.MjModel:
    spec = mujoco.MjSpec()
    spec.option.timestep = timestep
    parent = spec.worldbody
    for name in NAMES:
        parent = parent.add_body(name=f"{name}_link", pos=[0, 0, 0.05])
        parent.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
        parent.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.01, 0.02, 0], mass=0.05)
    slider = spec.worldbody.add_body(name="slider")
    slider.add_joint(name="s", type=mujoco.mjtJoint.mjJNT_SLIDE)
    slider.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], mass=0.05)
    return spec.compile()


def test_default_resolution_is_allegro_0p002_deg() -> None:
    assert math.isclose(ALLEGRO_ENCODER_RESOLUTION_RAD, 0.002 * math.pi / 180.0)
    assert JointEncoderConfig(joint_names=NAMES).resolution_rad == ALLEGRO_ENCODER_RESOLUTION_RAD


def test_positions_are_quantised_in_config_order() -> None:
    model = _model()
    data = mujoco.MjData(model)
    q = np.array([0.123456789, -1.0000123, 0.5])
    data.qpos[[model.joint(n).qposadr[0] for n in NAMES]] = q
    order = ("j2", "j0", "j1")
    enc = JointEncoder(JointEncoderConfig(joint_names=order, rate_hz=1000.0), model)
    r = enc.read(data, np.random.default_rng(0))
    res = ALLEGRO_ENCODER_RESOLUTION_RAD
    expected = res * np.round(q[[2, 0, 1]] / res)
    assert r.valid and r.names == order
    assert np.allclose(r.q, expected, rtol=0, atol=1e-15)
    assert np.max(np.abs(r.q - q[[2, 0, 1]])) <= res / 2 + 1e-15
    assert not np.array_equal(r.q, q[[2, 0, 1]])  # it did quantise


def test_coarse_resolution_steps() -> None:
    model = _model()
    data = mujoco.MjData(model)
    enc = JointEncoder(
        JointEncoderConfig(joint_names=("j0",), resolution_rad=0.1, rate_hz=1000.0), model
    )
    values = []
    for k, q in enumerate(np.linspace(0.0, 0.5, 51)):
        data.qpos[0] = q
        data.time = k * 0.001
        values.append(float(enc.read(data, np.random.default_rng(0)).q[0]))
    assert sorted(set(np.round(values, 12))) == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])


def test_noise_std() -> None:
    model = _model()
    data = mujoco.MjData(model)
    cfg = JointEncoderConfig(joint_names=NAMES, noise_std_rad=0.01, rate_hz=1000.0)
    enc = JointEncoder(cfg, model)
    rng = np.random.default_rng(4)
    qs = []
    for k in range(20_000):
        data.time = k * 0.001
        qs.append(enc.read(data, rng).q)
    assert np.all(np.abs(np.std(qs, axis=0) / 0.01 - 1.0) < 0.1)


def test_rate_and_delay() -> None:
    model = _model()
    data = mujoco.MjData(model)
    enc = JointEncoder(JointEncoderConfig(joint_names=NAMES, rate_hz=100.0, delay_s=0.005), model)
    rng = np.random.default_rng(0)
    out = []
    for _ in range(40):
        data.qpos[0] = data.time  # encode the time in the joint angle
        out.append(enc.read(data, rng))
        data.time += 0.001
    assert not any(r.valid for r in out[:5])
    assert all(r.valid for r in out[5:])
    assert [round(r.t * 1e3) for r in out[5:27:5]] == [0, 0, 10, 10, 20]
    assert out[17].q[0] == pytest.approx(0.010, abs=ALLEGRO_ENCODER_RESOLUTION_RAD)


def test_unknown_and_non_hinge_joints() -> None:
    model = _model()
    with pytest.raises(SensorError, match=r"'j9'.*j0, j1, j2"):
        JointEncoder(JointEncoderConfig(joint_names=("j0", "j9")), model)
    with pytest.raises(SensorError, match=r"'s' is not a hinge"):
        JointEncoder(JointEncoderConfig(joint_names=("s",)), model)
    with pytest.raises(SensorError, match="exceeds the physics rate"):
        JointEncoder(JointEncoderConfig(joint_names=NAMES, rate_hz=1000.0), _model(0.002))


@pytest.mark.parametrize(
    ("kw", "pattern"),
    [
        ({"joint_names": ()}, r"non-empty"),
        ({"joint_names": ("a", "a")}, r"unique.*'a', 'a'"),
        ({"resolution_rad": -1e-5}, r"resolution_rad.*-1e-05"),
        ({"noise_std_rad": float("nan")}, r"noise_std_rad.*nan"),
        ({"rate_hz": -1.0}, r"rate_hz.*-1.0"),
    ],
)
def test_config_validation(kw: dict[str, object], pattern: str) -> None:
    base: dict[str, object] = {"joint_names": NAMES}
    with pytest.raises(ConfigError, match=pattern):
        JointEncoderConfig(**(base | kw))  # type: ignore[arg-type]


@pytest.mark.parametrize("noise", [0.0, 1e-3], ids=["noiseless", "noisy"])
@pytest.mark.parametrize("order", [NAMES, ("j2", "j0", "j1")], ids=["contiguous", "shuffled"])
def test_a_sample_quantised_at_delivery_equals_the_stage_pipeline(
    order: tuple[str, ...], noise: float
) -> None:
    """Issue 13: the noise is drawn when a sample is taken and the quantiser runs (in floats)
    when it is delivered; the reading is the stages' (noise, then Quantize) bit for bit, signed
    zeros included, with the same draws, and qpos is left alone."""
    model = _model()
    data = mujoco.MjData(model)
    cfg = JointEncoderConfig(joint_names=order, rate_hz=1000.0, noise_std_rad=noise)
    enc = JointEncoder(cfg, model)
    rng, ref = np.random.default_rng(4), np.random.default_rng(4)
    for k in range(50):
        data.qpos[:] = rng.uniform(-3.0, 3.0, model.nq)
        ref.uniform(-3.0, 3.0, model.nq)
        data.qpos[k % model.nq] = (-1.0) ** k * 1e-8  # rounds to a zero that keeps its sign
        data.time = k * 1e-3
        before = data.qpos.copy()
        got = enc.read(data, rng)
        want = enc._quantize(enc._noise(enc.ideal_q(data), ref))
        assert got.q.tobytes() == want.tobytes() and not got.q.flags.writeable
        np.testing.assert_array_equal(data.qpos, before)
