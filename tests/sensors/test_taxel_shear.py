"""The taxel arrays' shear channel: consistent with the solver's friction over the footprint
(a box pushed sideways on a dome and on the flat pad), its noise, gate, range and quantisation,
arrays without it, and the fingertip estimate it gives (the 3-axis sensor's, for a sliding
load)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.estimation.fingertip_contact import (
    estimate_fingertip_contact,
    estimate_fingertip_contact_tactile,
)
from inhand.models.sensor_mounts import add_tactile_dome, add_tactile_pad
from inhand.sensors.fingertip_force import contact_force_on_geom_W
from inhand.sensors.readings import Force3
from inhand.sensors.tactile_array import TactileArrayConfig, TactileArraySensor
from inhand.sensors.taxel_shear import TaxelShear, TaxelShearConfig, ideal_taxel_shear

IDEAL = {"noise_std_n": 0.0, "threshold_n": 0.0, "delay_s": 0.0}
BOX_KG = 0.2
G = 9.81


def pushed_box(
    *, dome: bool, push_n: float = 0.0, slide_m_s: float | None = None, friction: float = 1.0
) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """A 0.2 kg box resting on a fixed dome (pole up) or flat pad, free to slide along x and z,
    pushed along +x by ``push_n`` or driven along x at ``slide_m_s`` (a stiff velocity servo:
    it slides at the friction limit). The pad's frame P is the world frame."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = 0.001
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.noslip_iterations = 5
    base = spec.worldbody.add_body(name="base")
    if dome:
        add_tactile_dome(base, name="s", radius_m=0.01, friction=friction)
        z0 = 0.0155
    else:
        add_tactile_pad(base, name="s")
        z0 = 0.0055
    box = spec.worldbody.add_body(name="box", pos=[0.0021, -0.0013, z0])
    for name, axis in (("x", [1.0, 0.0, 0.0]), ("z", [0.0, 0.0, 1.0])):
        box.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
    box.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.01, 0.01, 0.005],
        mass=BOX_KG,
        friction=[friction, 0.005, 0.0001],
    )
    if slide_m_s is not None:
        act = spec.add_actuator(name="vx", target="x", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_velocity(kv=200.0)
    model = spec.compile()
    data = mujoco.MjData(model)
    for k in range(600):
        if k >= 200:
            data.qfrc_applied[0] = push_n
            if slide_m_s is not None:
                data.ctrl[0] = slide_m_s
        mujoco.mj_step(model, data)
    return model, data


def _sensor(model: mujoco.MjModel, dome: bool, **kw: object) -> TactileArraySensor:
    geometry = {"rows": 9, "cols": 9, "pitch_m": 0.002} if dome else {}
    cfg = TactileArrayConfig(name="s", **geometry, **kw)  # type: ignore[arg-type]
    return TactileArraySensor(cfg, model)


@pytest.mark.parametrize("dome", [True, False])
def test_shear_sums_to_the_solver_friction_of_a_box_pushed_sideways(dome: bool) -> None:
    model, data = pushed_box(dome=dome, push_n=1.0)
    s = _sensor(model, dome, **IDEAL, shear=TaxelShearConfig(noise_std_n=0.0))
    assert abs(data.qvel[0]) < 1e-6  # it sticks: the friction balances the push exactly
    t_P = s.tangential_force_P(data)
    np.testing.assert_allclose(t_P, [1.0, 0.0, 0.0], atol=1e-6)  # the box drags the pad +x
    shear = s.ideal_shear_P(data)
    normal = s.ideal_force_n(data)
    np.testing.assert_allclose(shear.sum(axis=(0, 1)), t_P, rtol=1e-9, atol=1e-12)
    assert normal.sum() == pytest.approx(BOX_KG * G, rel=1e-6)
    # the same footprint and spreading: each taxel carries its normal share of the friction
    np.testing.assert_allclose(shear[..., 0], normal / normal.sum(), atol=1e-12)
    # normal + shear is the total force on the pad a 3-axis sensor would measure
    f_W = contact_force_on_geom_W(model, data, s.pad_geom_id)
    np.testing.assert_allclose(f_W, [1.0, 0.0, -BOX_KG * G], atol=1e-6)
    # the reading delivers it (ideal stages: exact up to the 1 mN quantisation per taxel)
    img = s.read(data, np.random.default_rng(0))
    assert img.shear_P is not None and img.shear_P.shape == (*normal.shape, 3)
    np.testing.assert_allclose(img.shear_P.sum(axis=(0, 1)), t_P, atol=normal.size * 1e-3)
    assert np.all(img.shear_P[img.force_n == 0.0] == 0.0)


def test_without_a_push_the_shear_is_zero_and_sliding_gives_the_drag() -> None:
    model, data = pushed_box(dome=True)
    s = _sensor(model, True, **IDEAL, shear=TaxelShearConfig(noise_std_n=0.0))
    np.testing.assert_allclose(s.ideal_shear_P(data), 0.0, atol=1e-9)
    model, data = pushed_box(dome=True, slide_m_s=0.01)
    s = _sensor(model, True, **IDEAL, shear=TaxelShearConfig(noise_std_n=0.0))
    assert data.qvel[0] > 1e-4  # sliding, dragged by the velocity servo
    shear_sum = s.ideal_shear_P(data).sum(axis=(0, 1))
    assert shear_sum[0] == pytest.approx(float(data.actuator_force[0]), rel=1e-6)  # the drag
    assert shear_sum[0] == pytest.approx(1.0 * BOX_KG * G, rel=1e-3)  # at the limit: mu N
    assert abs(shear_sum[1]) < 1e-9 and abs(shear_sum[2]) < 1e-9


def test_an_array_without_the_channel_reports_none_and_the_same_normal_image() -> None:
    model, data = pushed_box(dome=True, push_n=1.0)
    plain = _sensor(model, True, delay_s=0.0).read(data, np.random.default_rng(5))
    assert plain.shear_P is None
    skin = _sensor(model, True, delay_s=0.0, shear=TaxelShearConfig()).read(
        data, np.random.default_rng(5)
    )
    assert skin.shear_P is not None
    # the normal channel draws its noise first: the same image with or without shear
    np.testing.assert_array_equal(skin.force_n, plain.force_n)


def test_shear_noise_gate_range_and_quantisation() -> None:
    cfg = TaxelShearConfig(noise_std_n=0.01, range_n=0.3, resolution_n=0.002)
    stage = TaxelShear(cfg)
    rng = np.random.default_rng(1)
    normal = np.zeros((9, 9))
    normal[2:7, 2:7] = 0.5  # 25 taxels in contact
    ideal = np.zeros((9, 9, 3))
    ideal[4, 4] = [0.8, -0.6, 0.0]  # 1 N on one taxel: beyond the 0.3 N range
    draws = []
    for _ in range(400):
        shear, saturated = stage(ideal, normal, rng)
        assert saturated
        draws.append(shear)
    s = np.array(draws)
    q = s / cfg.resolution_n
    np.testing.assert_allclose(q, np.round(q), atol=1e-9)  # quantised per axis
    assert np.all(s[:, normal == 0.0] == 0.0)  # no contact, no shear
    # the clipped taxel: its magnitude at the range, its direction kept
    clipped = s[:, 4, 4]
    np.testing.assert_allclose(np.linalg.norm(clipped, axis=1), 0.3, atol=cfg.resolution_n)
    np.testing.assert_allclose(clipped.mean(axis=0), [0.24, -0.18, 0.0], atol=0.003)
    # the others: zero mean, the configured std on every axis
    touched = normal > 0.0
    touched[4, 4] = False
    others = s[:, touched]
    assert abs(others.mean()) < 0.001
    assert np.std(others) == pytest.approx(0.01, rel=0.05)
    quiet, sat = stage(np.zeros((9, 9, 3)), normal, rng)
    assert not sat and np.max(np.linalg.norm(quiet, axis=-1)) < 0.3


def test_ideal_shear_shares_and_bad_settings() -> None:
    f = np.array([[1.0, 3.0], [0.0, 0.0]])
    np.testing.assert_allclose(
        ideal_taxel_shear(f, np.array([0.4, 0.0, -0.8])).sum(axis=(0, 1)), [0.4, 0.0, -0.8]
    )
    np.testing.assert_array_equal(ideal_taxel_shear(np.zeros((2, 2)), np.ones(3)), 0.0)
    with pytest.raises(ConfigError, match="range_n"):
        TaxelShearConfig(range_n=0.0)
    with pytest.raises(ConfigError, match="resolution_n"):
        TaxelShearConfig(range_n=0.01, resolution_n=0.02)
    with pytest.raises(ConfigError, match="noise_std_n"):
        TaxelShearConfig(noise_std_n=-1.0)
    with pytest.raises(ConfigError, match="TaxelShearConfig or None"):
        TactileArrayConfig(name="pad", shear=0.005)  # type: ignore[arg-type]


def test_the_dome_estimate_with_shear_is_the_3axis_estimate_for_a_sliding_load() -> None:
    """A box dragged over the dome's pole at the friction limit (45 deg off the normal): the
    taxel dome with shear gives the 3-axis sensor's force and point; without shear it misses
    the friction."""
    model, data = pushed_box(dome=True, slide_m_s=0.01)
    s = _sensor(model, True, delay_s=0.0, shear=TaxelShearConfig())
    s_plain = _sensor(model, True, delay_s=0.0)
    geometry = {"center_L": np.zeros(3), "radius": 0.01}
    f_true = contact_force_on_geom_W(model, data, s.pad_geom_id)  # P = S = L = W here
    assert np.degrees(np.arctan2(np.hypot(*f_true[:2]), -f_true[2])) == pytest.approx(45, abs=0.1)
    ref = estimate_fingertip_contact(Force3(t=0.0, force_S=f_true), **geometry)
    blob = {"threshold_n": 0.01, "grow_threshold_n": 0.004}
    img = s.read(data, np.random.default_rng(2))
    est = estimate_fingertip_contact_tactile(img, **geometry, **blob)  # type: ignore[arg-type]
    assert est.valid and ref.valid
    assert est.force_n == pytest.approx(ref.force_n, rel=0.02)
    np.testing.assert_allclose(est.force_L, ref.force_L, atol=0.02 * ref.force_n)
    assert np.linalg.norm(est.p_L - ref.p_L) < 3e-4  # m; the two are 7.9 mm from the pole
    np.testing.assert_allclose(est.normal_L, ref.normal_L, atol=0.03)
    # the centroid option: the same total force, the point at the true contact (the pole)
    cen = estimate_fingertip_contact_tactile(img, **geometry, **blob, point="centroid")  # type: ignore[arg-type]
    np.testing.assert_allclose(cen.force_L, est.force_L, atol=1e-12)
    assert np.linalg.norm(cen.p_L - [0.0, 0.0, 0.01]) < 3e-4
    # a pressure-only dome sees the normal force alone: 45 deg and |f| / sqrt(2) off
    plain = estimate_fingertip_contact_tactile(
        s_plain.read(data, np.random.default_rng(2)),
        **geometry,
        **blob,  # type: ignore[arg-type]
    )
    assert plain.force_n == pytest.approx(ref.force_n / np.sqrt(2), rel=0.02)
    assert np.linalg.norm(plain.p_L - ref.p_L) > 7e-3
