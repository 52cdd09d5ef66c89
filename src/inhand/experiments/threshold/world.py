"""The s4 world: the arm with its two dome fingers, the object held out between the fingertips
by the hand-over weld, two optical domes (41 elements each, Table 2's 25 ms sampling) and the
joint encoders, behind a SimPlant.

The fingers start open around the grasp centre: last links level, the dome centres 40 mm either
side of it along x_B. The object's contacts win over the domes' (MuJoCo priority 2) and carry the
series stiffness of dome and object (:mod:`~inhand.experiments.threshold.objects`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.kinematics.s4_robot import S4Kinematics
from inhand.models.arms import s4_arm_robot as s4
from inhand.models.scene import HANDOVER_EQUALITY, OBJECT_BODY, PhysicsOptions, compose_scene
from inhand.models.sensor_domes import dome_names
from inhand.runtime.hosted_plant import HostedPlant
from inhand.sensors.joint_encoder import JointEncoder, JointEncoderConfig
from inhand.sensors.optical_dome import DomeLayout, OpticalDomeConfig, OpticalDomeSensor
from inhand.sim.plant import SimPlant, SimPlantConfig
from inhand.sim.truth import Truth

from .objects import CONTACT_IMPEDANCE, S4Object, contact_solref

__all__ = [
    "DOME_KEYS",
    "DOME_RATE_HZ",
    "PREGRASP_POSE",
    "S4World",
    "build_s4_world",
    "hosted_s4_world",
]

FloatArray = NDArray[np.float64]

DOME_RATE_HZ = 40.0
"""s4 Table 2: the sensor is sampled every 25 ms."""
DOME_KEYS: dict[str, str] = {f: f"{f}_dome" for f in s4.FINGERS}
_OPEN_HALF_WIDTH_M = 0.04


def _pregrasp_pose(kin: S4Kinematics) -> FloatArray:
    """OPEN_POSE with each finger's dome centre 40 mm from the grasp axis, last link level."""
    g = kin.finger
    half = s4.S4RobotGeometry().finger_spacing_m / 2
    t2 = math.asin((half - _OPEN_HALF_WIDTH_M - g.l4_m) / g.l3_m)
    q = np.array(s4.OPEN_POSE, dtype=float)
    for f in s4.FINGERS:
        q[kin.finger_slice(f)] = (0.0, t2, math.pi / 2 - t2)
    return q


PREGRASP_POSE = _pregrasp_pose(s4.s4_kinematics())
"""The posture every trial starts in (rad, joint-vector order)."""


@dataclass
class S4World:
    """One trial's world.

    Attributes:
        plant: the SimPlant (the controller's only way in).
        kinematics: the robot's controller-facing model.
        obj: the object (ground truth; metrics only).
        center_B: the grasp centre, m, in B (between the open fingertips).
        model: the compiled scene (rendering, benchmarks).
    """

    plant: SimPlant
    kinematics: S4Kinematics
    obj: S4Object
    center_B: FloatArray
    model: mujoco.MjModel


def _set_object_contact(model: mujoco.MjModel, obj: S4Object) -> None:
    """The object's geom: priority over the domes, constant impedance, the stated stiffness."""
    g = model.geom(f"{OBJECT_BODY}_geom").id
    w_obj = float(model.body_invweight0[model.body(OBJECT_BODY).id, 0])
    tip = model.geom(dome_names(s4.DOME_PREFIXES["f1"]).pad_geom).id
    w_tip = float(model.body_invweight0[model.geom_bodyid[tip], 0])
    model.geom_priority[g] = 2
    d = CONTACT_IMPEDANCE
    model.geom_solimp[g] = (d, d, 0.001, 0.5, 2.0)
    model.geom_solref[g] = contact_solref(obj.contact_stiffness_n_per_m, w_obj + w_tip)


def build_s4_world(
    obj: S4Object,
    rng: np.random.Generator,
    *,
    timestep_s: float = 0.0005,
    impratio: float = 100.0,
    handover_solref: tuple[float, float] = (0.002, 1.0),
) -> S4World:
    """The world for ``obj``; every sensor draws its noise from ``rng``."""
    kin = s4.s4_kinematics()
    robot = s4.build_s4_robot()
    probe = robot.compile()
    data = mujoco.MjData(probe)
    data.qpos[:] = PREGRASP_POSE
    mujoco.mj_forward(probe, data)
    center_B = 0.5 * (kin.tip_B("f1", PREGRASP_POSE) + kin.tip_B("f2", PREGRASP_POSE))
    b = probe.body(s4.BASE_BODY).id
    center_W = data.xpos[b] + data.xmat[b].reshape(3, 3) @ center_B
    spec = compose_scene(
        robot,
        obj.spec,
        object_pos_W=center_W,
        options=PhysicsOptions(
            timestep=timestep_s, impratio=impratio, noslip_iterations=0,
            handover_solref=handover_solref,
        ),
    )  # fmt: skip
    model = spec.compile()
    _set_object_contact(model, obj)
    domes = [
        OpticalDomeSensor(
            OpticalDomeConfig(
                name=DOME_KEYS[f],
                prefix=s4.DOME_PREFIXES[f],
                layout=DomeLayout(),
                rate_hz=DOME_RATE_HZ,
                delay_s=1.0 / DOME_RATE_HZ,
            ),
            model,
        )
        for f in s4.FINGERS
    ]
    encoder = JointEncoder(JointEncoderConfig(joint_names=s4.JOINT_NAMES, rate_hz=400.0), model)
    plant = SimPlant(
        model,
        config=SimPlantConfig(
            actuators=s4.JOINT_NAMES,
            palm_body=s4.BASE_BODY,
            object_body=OBJECT_BODY,
            object_geom=f"{OBJECT_BODY}_geom",
            finger_geoms={f: dome_names(s4.DOME_PREFIXES[f]).pad_geom for f in s4.FINGERS},
            handover_equality=HANDOVER_EQUALITY,
            crush_force_n=obj.spec.crush_force,
        ),
        joint_sensor=encoder,
        sensors=domes,
        rng=rng,
    )
    plant.set_joint_positions(PREGRASP_POSE)
    return S4World(plant=plant, kinematics=kin, obj=obj, center_B=center_B, model=model)


def hosted_s4_world(world: S4World) -> HostedPlant[Truth]:
    """The world's plant as the runtime serves it: its truth (for metrics) and the hand-over's
    release as the ``release_object`` action."""
    plant = world.plant
    return HostedPlant(
        plant=plant, truth=plant.truth, actions={"release_object": plant.release_object}
    )
