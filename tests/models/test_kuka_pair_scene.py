"""The s2 scene: object on its pedestal at the pads' height, tag in view, foam behind the pads."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.models.arms import kuka_pair as kp
from inhand.models.arms.kuka_pair_scene import (
    CAMERA_NAME,
    TAG_SITE,
    KukaPairScene,
    build_kuka_pair_scene,
)
from inhand.models.objects import ObjectSpec
from inhand.sensors.fiducial_camera import NoisyPoseConfig, NoisyPoseSensor

BOX = ObjectSpec(name="box", shape="box", size=(0.08, 0.03, 0.03), mass=0.2, friction=1.0)


def _settled() -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec, _ = build_kuka_pair_scene(BOX)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    for _ in range(250):
        mujoco.mj_step(model, data)
    return model, data


def test_the_object_rests_between_the_open_pads_and_the_camera_sees_its_tag() -> None:
    model, data = _settled()
    p = data.xpos[model.body("object").id]
    np.testing.assert_allclose(p, [0.0, 0.0, kp.OPEN_HEIGHT_M], atol=5e-4)  # on the pedestal
    pads = np.array([data.site_xpos[model.site(s).id] for s in kp.TIP_SITES])
    assert np.linalg.norm(pads[0] - pads[1]) == pytest.approx(kp.OPEN_SEPARATION_M, abs=1e-4)
    np.testing.assert_allclose(pads[:, 2], kp.OPEN_HEIGHT_M, atol=1e-4)
    cam = NoisyPoseSensor(
        NoisyPoseConfig(
            name="marker", camera=CAMERA_NAME, tag_id=0, tag_size_m=0.04, tag_site=TAG_SITE
        ),
        model,
    )
    assert cam.visible(data)


def test_the_foam_hinges_are_passive_and_outside_the_joint_vector() -> None:
    model, _ = _settled()
    foam = [model.joint(i).name for i in range(model.njnt) if "_foam_" in model.joint(i).name]
    assert len(foam) == 6 and not set(foam) & set(kp.JOINT_NAMES)
    assert model.nu == len(kp.JOINT_NAMES)
    assert all(model.jnt_stiffness[model.joint(j).id] > 0 for j in foam)


def test_objects_the_scene_cannot_tag_or_grasp_are_refused() -> None:
    with pytest.raises(ConfigError, match="boxes or cylinders"):
        build_kuka_pair_scene(ObjectSpec(name="ball", shape="sphere", size=(0.04,), mass=0.1,
                                         friction=1.0))  # fmt: skip
    with pytest.raises(ConfigError, match="does not fit"):
        build_kuka_pair_scene(BOX, scene=KukaPairScene(tag_size_m=0.06))
    with pytest.raises(ConfigError, match="pedestal"):
        build_kuka_pair_scene(BOX, scene=KukaPairScene(pedestal_half_width_m=0.05))
