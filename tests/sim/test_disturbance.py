"""A shove is the world's: it pushes the object along a direction fixed in the object, on time."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.sensors.joint_encoder import JointEncoder, JointEncoderConfig
from inhand.sim.disturbance import ObjectShove, ShovedPlant
from inhand.sim.plant import SimPlantConfig

MASS, YAW = 0.2, 0.5


def _plant(shoves: tuple[ObjectShove, ...]) -> ShovedPlant:
    """A free 0.2 kg box turned 0.5 rad about z, no gravity, and a one-joint 'robot'."""
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    palm = spec.worldbody.add_body(name="palm", pos=[0.0, 0.0, 0.0])
    link = palm.add_body(name="link", pos=[0.0, -1.0, 0.0])
    link.add_joint(name="j", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
    link.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], contype=0, conaffinity=0)
    act = spec.add_actuator(name="j", target="j", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.gainprm[0], act.biasprm[1] = 1.0, -1.0
    act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
    obj = spec.worldbody.add_body(
        name="object", pos=[0.0, 0.0, 0.0], quat=[math.cos(YAW / 2), 0.0, 0.0, math.sin(YAW / 2)]
    )
    obj.add_freejoint(name="object_free")
    obj.add_geom(name="object_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02] * 3, mass=MASS)
    model = spec.compile()
    return ShovedPlant(
        model,
        config=SimPlantConfig(
            actuators=("j",), palm_body="palm", object_body="object", object_geom="object_geom"
        ),
        joint_sensor=JointEncoder(JointEncoderConfig(joint_names=("j",), rate_hz=500.0), model),
        sensors=(),
        rng=np.random.default_rng(0),
        shoves=shoves,
    )


def _v(plant: ShovedPlant) -> np.ndarray:
    """The object's linear velocity in world axes (a free joint's first three dofs)."""
    return np.array(plant.data.joint("object_free").qvel[:3])


def test_a_shove_gives_the_impulse_along_its_object_fixed_direction_and_stops() -> None:
    shove = ObjectShove(start_s=0.1, duration_s=0.05, force_n=2.0)
    plant = _plant((shove,))
    dt = plant.physics_dt
    plant.step(round(0.1 / dt) - 1)
    assert np.allclose(_v(plant), 0.0)  # nothing before it starts
    plant.step(round(0.15 / dt))
    v = _v(plant)
    expected = 2.0 * 0.05 / MASS * np.array([-math.sin(YAW), math.cos(YAW), 0.0])
    np.testing.assert_allclose(v, expected, rtol=0.02, atol=1e-9)
    assert np.allclose(plant.data.xfrc_applied[plant._shoved_body], 0.0)  # off again
    plant.step(50)
    np.testing.assert_allclose(_v(plant), v, atol=1e-9)  # no force after it


def test_without_shoves_an_applied_wrench_is_left_alone() -> None:
    plant = _plant(())
    plant.apply_object_wrench(np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
    plant.step(100)
    assert _v(plant)[0] > 0.0


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"start_s": -1.0}, "start_s"),
        ({"duration_s": 0.0}, "duration_s"),
        ({"force_n": float("nan")}, "force_n"),
        ({"direction_O": (0.0, 0.0, 0.0)}, "direction_O"),
    ],
)
def test_bad_shoves_name_the_value(kwargs: dict, needle: str) -> None:
    base = {"start_s": 0.1, "duration_s": 0.05, "force_n": 1.0}
    with pytest.raises(ConfigError, match=needle):
        ObjectShove(**{**base, **kwargs})
