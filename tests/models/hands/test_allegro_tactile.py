"""The Allegro hand with tactile fingertips: the plain hand's geometry, mass and contacts, with a
taxel dome on each fingertip whose taxels lie on the fingertip sphere."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.models.hands.allegro import (
    FINGER_NAMES,
    PREGRASP_POSE,
    TACTILE_MOUNT_NAMES,
    TIP_RADIUS,
    TactileTips,
    build_allegro_hand,
    tip_geom_name,
)
from inhand.sensors.tactile_array import TactileArrayConfig, TactileArraySensor


@pytest.fixture(scope="module")
def models() -> tuple[mujoco.MjModel, mujoco.MjModel]:
    return build_allegro_hand().compile(), build_allegro_hand(tactile_tips=TactileTips()).compile()


def _forward(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    data.qpos[:] = PREGRASP_POSE
    mujoco.mj_forward(model, data)
    return data


def test_the_plain_hand_has_no_taxels(models: tuple[mujoco.MjModel, mujoco.MjModel]) -> None:
    plain, _ = models
    assert plain.nsensor == 0 and plain.nmesh == 0
    for f in FINGER_NAMES:
        assert plain.geom(tip_geom_name(f)).name == f"{f}_tip"


def test_tactile_tips_keep_kinematics_mass_and_contact(
    models: tuple[mujoco.MjModel, mujoco.MjModel],
) -> None:
    plain, tactile = models
    dp, dt = _forward(plain), _forward(tactile)
    assert tactile.nq == plain.nq == 16 and tactile.nu == plain.nu
    for f in FINGER_NAMES:
        a, b = plain.geom(f"{f}_tip"), tactile.geom(tip_geom_name(f, tactile=True))
        # same sphere at the same place, same contact parameters
        np.testing.assert_allclose(dt.geom_xpos[b.id], dp.geom_xpos[a.id], atol=1e-12)
        np.testing.assert_allclose(dt.site(f"{f}_tip").xpos, dp.site(f"{f}_tip").xpos)
        assert b.size[0] == a.size[0] == TIP_RADIUS
        for attr in ("condim", "priority", "friction", "solref", "solimp", "contype"):
            np.testing.assert_allclose(getattr(b, attr), getattr(a, attr), err_msg=attr)
        # same mass and centre of mass on the distal link, gravity compensated like the link
        distal_p, distal_t = plain.body(f"{f}_distal").id, tactile.body(f"{f}_distal").id
        assert tactile.body_subtreemass[distal_t] == pytest.approx(plain.body_subtreemass[distal_p])
        np.testing.assert_allclose(dt.subtree_com[distal_t], dp.subtree_com[distal_p], atol=1e-12)
        mount = tactile.body(f"{f}_tactile_body").id
        assert tactile.body_gravcomp[mount] == 1.0
        assert int(tactile.body_weldid[mount]) == distal_t


@pytest.mark.parametrize(
    ("finger", "mount"), list(zip(FINGER_NAMES, TACTILE_MOUNT_NAMES, strict=True))
)
def test_taxels_lie_on_the_fingertip_sphere_facing_along_the_finger(
    models: tuple[mujoco.MjModel, mujoco.MjModel], finger: str, mount: str
) -> None:
    _, tactile = models
    sensor = TactileArraySensor(TactileArrayConfig(name=mount, rows=9, cols=9), tactile)
    assert sensor.taxel_p_P is not None and sensor.taxel_n_P is not None
    p = sensor.taxel_p_P.reshape(-1, 3)
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), TIP_RADIUS, rtol=1e-6)
    # the pole along L's z (the finger's axis), the rim within a few deg of the equator
    np.testing.assert_allclose(sensor.taxel_n_P[4, 4], [0.0, 0.0, 1.0], atol=1e-9)
    assert np.min(p[:, 2]) > 0.0 and np.min(p[:, 2]) < 0.05 * TIP_RADIUS
    # the mount frame P is the dome centre with the distal link's axes (the controller's X_LP)
    site = tactile.site(f"{mount}_site").id
    data = _forward(tactile)
    np.testing.assert_allclose(data.site_xpos[site], data.site(f"{finger}_tip").xpos, atol=1e-12)
    R_WL = data.xmat[tactile.body(f"{finger}_distal").id].reshape(3, 3)
    np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), R_WL, atol=1e-12)


def test_bad_tactile_tips_are_refused() -> None:
    with pytest.raises(ConfigError, match=r"resolution.*\(1, 9\)"):
        TactileTips(resolution=(1, 9))
    with pytest.raises(ConfigError, match=r"solimp.*1\.5"):
        TactileTips(solimp=(0.9, 1.5, 0.001))
    with pytest.raises(ConfigError, match="thumbs"):
        tip_geom_name("thumbs")
