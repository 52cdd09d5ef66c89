"""Tactile mounts: element names, skin geometry in the mount frame, soft pad contacts."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.models.sensor_mounts import (
    PAD_SOLIMP,
    add_tactile_dome,
    add_tactile_pad,
    tactile_element_names,
)
from inhand.sensors.tactile_array import TactileArrayConfig, TactileArraySensor


def _pad_model(**kw: object) -> mujoco.MjModel:
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    carrier = spec.worldbody.add_body(
        name="carrier", pos=[0.1, 0.0, 0.2], quat=[0.5, 0.5, 0.5, 0.5]
    )
    add_tactile_pad(carrier, name="pad", **kw)  # type: ignore[arg-type]
    return spec.compile()


def test_pad_elements_sensor_size_and_soft_contact() -> None:
    model = _pad_model(rows=4, cols=6, pitch_m=0.004, oversample=2)
    names = tactile_element_names("pad")
    sensor = model.sensor(names.sensor)
    assert int(sensor.dim[0]) == 3 * 4 * 6 * 2 * 2  # depths + two slip blocks per vertex
    skin, pad = model.geom(names.skin_geom), model.geom(names.pad_geom)
    assert int(skin.contype[0]) == 0 and int(skin.conaffinity[0]) == 0
    assert int(pad.contype[0]) == 1
    np.testing.assert_allclose(pad.solimp[:3], PAD_SOLIMP)
    # the pad box's face is at the site: half-thickness behind it along the site's z
    assert int(model.site(names.site).bodyid[0]) == int(pad.bodyid[0])
    np.testing.assert_allclose(pad.size, [6 * 0.004 / 2, 4 * 0.004 / 2, 0.0025])


def test_skin_vertices_lie_on_the_face_in_the_mount_frame() -> None:
    model = _pad_model(rows=4, cols=6, pitch_m=0.004, oversample=2)
    s = TactileArraySensor(TactileArrayConfig(name="pad", rows=4, cols=6, pitch_m=0.004), model)
    v = s.vertex_p_P
    np.testing.assert_allclose(v[:, 2], 0.0, atol=1e-7)
    # 12 x 8 vertices at the centres of a 2 mm sub-grid: x in +-11 mm, y in +-7 mm
    np.testing.assert_allclose(np.sort(np.unique(v[:, 0].round(6))), (np.arange(12) - 5.5) * 0.002)
    np.testing.assert_allclose(np.sort(np.unique(v[:, 1].round(6))), (np.arange(8) - 3.5) * 0.002)


def test_dome_vertices_on_the_sphere_facing_the_site_z() -> None:
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    tip = spec.worldbody.add_body(name="tip")
    add_tactile_dome(tip, name="dome", radius_m=0.012, resolution=(7, 7))
    model = spec.compile()
    s = TactileArraySensor(TactileArrayConfig(name="dome", rows=7, cols=7, pitch_m=0.003), model)
    v = s.vertex_p_P
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 0.012, rtol=1e-5)
    assert np.all(v[:, 2] > 0.0)  # the dome covers the +z hemisphere of P
    assert np.max(v[:, 2]) == pytest.approx(0.012, rel=1e-4)  # odd resolution: a pole taxel


@pytest.mark.parametrize("mass_kg", [0.0, 0.05])
def test_mounts_weigh_what_they_are_given(mass_kg: float) -> None:
    """The skin is a sensing surface with no mass; the primitive weighs mass_kg (0: nothing)."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    carrier = spec.worldbody.add_body(name="carrier", pos=[0.0, 0.0, 0.2])
    carrier.add_freejoint()
    carrier.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], mass=0.1)
    add_tactile_pad(carrier, name="pad", mass_kg=mass_kg)
    add_tactile_dome(carrier, name="dome", radius_m=0.012, mass_kg=mass_kg)
    model = spec.compile()
    for name in ("pad", "dome"):
        body = int(model.geom(tactile_element_names(name).pad_geom).bodyid[0])
        assert float(model.body_mass[body]) == pytest.approx(mass_kg, abs=1e-12)
        assert float(model.geom(tactile_element_names(name).skin_geom).size[0]) >= 0.0
    assert float(model.body_subtreemass[model.body("carrier").id]) == pytest.approx(
        0.1 + 2 * mass_kg, abs=1e-9
    )


@pytest.mark.parametrize(
    "kw",
    [
        {"rows": 0},
        {"pitch_m": -0.005},
        {"oversample": 0},
        {"solimp": (0.9, 0.5, 0.001)},
        {"mass_kg": -0.01},
    ],
)
def test_bad_pad_arguments_raise(kw: dict[str, object]) -> None:
    with pytest.raises(ConfigError):
        _pad_model(**kw)
