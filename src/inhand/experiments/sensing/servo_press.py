"""A press rig for any registered hand: one fingertip pushed into a fixed box by position targets.

The identification step of s3's penetration-based force control (FACTS: displacement is not
force, so k must be identified per hand and posture): the finger starts touching the box's face
at a posture of its own, each press commands its tip-centre target ``depth`` past the touch
point along the face's inward normal n (the joints by
:func:`~inhand.kinematics.penetration_ik.solve_penetration_ik`), the hand settles, and the
fingertip force is estimated from the servo torques
(:func:`~inhand.estimation.servo_force.estimate_servo_tip_force`, averaged over a few readings
at the servo sensor's rate, minus the no-contact bias read at the touch posture). The box's
contact force on the fingertip (Truth) is recorded beside it, for comparison only. The box's
pose and n are the rig's (a calibration fixture's) knowledge: the estimate uses n as the
contact direction on the dome.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields, check_int
from inhand.control.interface import Command
from inhand.errors import ConfigError
from inhand.estimation.servo_force import estimate_servo_tip_force
from inhand.experiments.hand_world import base_pose
from inhand.kinematics.chain import point_jacobian
from inhand.kinematics.hand import FingerKinematics, HandKinematics
from inhand.kinematics.penetration_ik import solve_penetration_ik
from inhand.models.robot import RobotDescription
from inhand.models.scene import PhysicsOptions
from inhand.sensors.joint_encoder import JointEncoder, JointEncoderConfig
from inhand.sensors.readings import JointEffort
from inhand.sensors.servo_effort import (
    DEFAULT_CURRENT_NOISE_STD_A,
    ServoEffortConfig,
    ServoEffortSensor,
)
from inhand.sim.plant import SimPlant, SimPlantConfig
from inhand.spatial.rotations import matrix_to_quat, orthonormal_basis
from inhand.spatial.transforms import apply

__all__ = ["PRESS_BOX", "PressRig", "PressRow", "ServoPressConfig", "build_press_rig", "press"]

FloatArray = NDArray[np.float64]
PRESS_BOX = "press_box"
"""The fixed box's body; its geom is ``press_box_geom``."""


@dataclass(frozen=True, kw_only=True)
class ServoPressConfig:
    """The rig and its presses.

    Attributes:
        finger: the pressing finger.
        posture: that finger's joints at the touch, rad; None: the middle of its joint ranges.
        press_dir_W: the inward normal n of the box face in the palm frame {W}; None: the tip
            Jacobian's first left singular vector (the direction the joints move the tip most
            in; with equal servo gains a push along it deflects the servos along it, so the
            tip does not slide and friction stays out of the press), signed along J 1.
        depths_m: target depths past the touch point, m, each > 0.
        settle_s: time each press settles before it is read, s.
        samples: servo readings averaged per press (taken at the sensor's rate), >= 1.
        current_noise_std_a: the servo current noise, A (the sensor's default, 5 mA).
        tip_geom: the finger's colliding tip geom; None: its fingertip-force mount's geom if
            the description has one, else the geom named like its tip site.
        box_half_m: half sizes of the box, m (z along n).
        physics: MuJoCo options.
    """

    finger: str = "index"
    posture: tuple[float, ...] | None = None
    press_dir_W: tuple[float, float, float] | None = None
    depths_m: tuple[float, ...] = (1e-3, 2e-3, 3e-3, 4e-3, 5e-3)
    settle_s: float = 2.0
    samples: int = 10
    current_noise_std_a: float = DEFAULT_CURRENT_NOISE_STD_A
    tip_geom: str | None = None
    box_half_m: tuple[float, float, float] = (0.015, 0.015, 0.005)
    physics: PhysicsOptions = field(default_factory=PhysicsOptions)

    def __post_init__(self) -> None:
        check_fields(self, positive=("settle_s",), non_negative=("current_noise_std_a",))
        check_int(self, "samples", minimum=1)
        if not self.depths_m or not all(np.isfinite(d) and d > 0 for d in self.depths_m):
            raise ConfigError(f"depths_m must be depths > 0 m, got {self.depths_m!r}")
        if not all(np.isfinite(h) and h > 0 for h in self.box_half_m) or len(self.box_half_m) != 3:
            raise ConfigError(f"box_half_m must be 3 sizes > 0 m, got {self.box_half_m!r}")


@dataclass(frozen=True, kw_only=True)
class PressRow:
    """One press, after settling.

    Attributes:
        depth_m: commanded target depth past the touch point, m.
        push_est_W: the push the servo estimate gives (the force the tip applies), N, {W}.
        push_true_W: the push the box receives (Truth), N, {W}.
        residual_nm: the estimate's unexplained torque, N m.
        penetration_m: how far the tip centre really went past the touch point along n, m.
        saturated: a servo was at its torque limit.
    """

    depth_m: float
    push_est_W: FloatArray
    push_true_W: FloatArray
    residual_nm: float
    penetration_m: float
    saturated: bool


@dataclass
class PressRig:
    """The compiled rig.

    Attributes:
        plant: the plant (hand + fixed box).
        hand: the hand's kinematics.
        finger: the pressing finger.
        q_touch: the hand's joints with the tip touching the face, rad.
        p_touch_W: the tip centre there, m, {W}.
        n_W: the face's inward normal, {W}.
        effort_sensor: the servo current sensor's reading key.
    """

    plant: SimPlant
    hand: HandKinematics
    finger: FingerKinematics
    q_touch: FloatArray
    p_touch_W: FloatArray
    n_W: FloatArray
    effort_sensor: str = "servo_effort"


def _direction(
    finger: FingerKinematics, q: FloatArray, given: tuple[float, ...] | None
) -> FloatArray:
    if given is None:
        J = point_jacobian(finger.chain, q, finger.tip_center_L)
        n = np.linalg.svd(J)[0][:, 0]
        n = -n if float(n @ (J @ np.ones(finger.chain.dof))) < 0 else n
    else:
        n = np.asarray(given, dtype=float)
    norm = float(np.linalg.norm(n))
    if not (np.all(np.isfinite(n)) and norm > 1e-9):
        raise ConfigError(f"the press direction must be a non-zero vector, got {n.tolist()}")
    return n / norm


def _tip_geom(
    robot: RobotDescription[HandKinematics], f: FingerKinematics, given: str | None
) -> str:
    if given is not None:
        return given
    mounts = {m.name: m for m in robot.sensors}
    mount = mounts.get(f.sensor)
    return mount.geom if mount is not None and mount.geom else f.tip_site


def build_press_rig(
    robot: RobotDescription[HandKinematics], config: ServoPressConfig, rng: np.random.Generator
) -> PressRig:
    """The hand with a fixed box whose face touches the finger's tip at its posture."""
    hand = robot.kinematics()
    f = hand.finger(config.finger)
    q_f = (
        0.5 * (f.lower + f.upper)
        if config.posture is None
        else np.clip(np.asarray(config.posture, dtype=float), f.lower, f.upper)
    )
    if q_f.shape != (f.chain.dof,):
        raise ConfigError(f"posture must have {f.chain.dof} joints for the {f.name}")
    q = np.array(robot.open_pose, dtype=float)
    q[list(f.joint_indices)] = q_f
    p = f.fk(q_f)[:3, 3]
    n = _direction(f, q_f, config.press_dir_W)
    spec = robot.build_spec()
    config.physics.apply(spec)
    X = base_pose(spec, robot.base_body)
    centre_B = p + (f.tip_radius + config.box_half_m[2]) * n
    body = spec.worldbody.add_body(
        name=PRESS_BOX,
        pos=apply(X, centre_B).tolist(),
        quat=matrix_to_quat(X[:3, :3] @ orthonormal_basis(n)).tolist(),
    )
    body.add_geom(
        name=f"{PRESS_BOX}_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(config.box_half_m)
    )
    model = spec.compile()
    effort = ServoEffortSensor(
        ServoEffortConfig(
            actuators=robot.actuator_names, current_noise_std_a=config.current_noise_std_a
        ),
        model,
    )
    plant = SimPlant(
        model,
        config=SimPlantConfig(
            actuators=robot.actuator_names,
            palm_body=robot.base_body,
            object_body=PRESS_BOX,
            object_geom=f"{PRESS_BOX}_geom",
            finger_geoms={f.name: _tip_geom(robot, f, config.tip_geom)},
        ),
        joint_sensor=JointEncoder(JointEncoderConfig(joint_names=robot.joint_names), model),
        sensors=[effort],
        rng=rng,
    )
    plant.set_joint_positions(q)
    return PressRig(plant=plant, hand=hand, finger=f, q_touch=q, p_touch_W=p, n_W=n)


def _mean_reading(rig: PressRig, samples: int) -> tuple[FloatArray, FloatArray, bool]:
    """(q, tau, saturated): the mean of ``samples`` successive servo readings and encoders."""
    plant, sat, last_t = rig.plant, False, -1.0
    qs: list[FloatArray] = []
    taus: list[FloatArray] = []
    while len(taus) < samples:
        plant.step()
        obs = plant.read()
        e = obs.readings[rig.effort_sensor]
        assert isinstance(e, JointEffort)
        if e.valid and e.t > last_t:
            last_t = e.t
            qs.append(obs.joints.q)
            taus.append(e.tau)
            sat = sat or e.saturated
    return np.mean(qs, axis=0), np.mean(taus, axis=0), sat


def press(rig: PressRig, config: ServoPressConfig) -> tuple[PressRow, ...]:
    """Settle at the touch (the no-contact bias), then press to each depth and read."""
    plant, f, idx = rig.plant, rig.finger, list(rig.finger.joint_indices)
    steps = max(1, round(config.settle_s / plant.physics_dt))
    plant.step(steps)
    _, tau_0, _ = _mean_reading(rig, config.samples)
    rows: list[PressRow] = []
    q_prev = rig.q_touch
    for depth in config.depths_m:
        target = rig.p_touch_W + depth * rig.n_W
        q_prev = solve_penetration_ik(rig.hand, {f.name: target}, q_prev).q
        plant.write(Command(q_target=q_prev))
        plant.step(steps)
        q, tau, saturated = _mean_reading(rig, config.samples)
        est = estimate_servo_tip_force(
            f, q[idx], tau[idx], tau_0[idx], contact_dir_W=rig.n_W, t=plant.time
        )
        truth = plant.truth().finger_force_P[f.name]
        tip = f.fk(q[idx])[:3, 3]
        rows.append(
            PressRow(
                depth_m=depth,
                push_est_W=est.push_W,
                push_true_W=-np.asarray(truth, dtype=float),
                residual_nm=est.residual_nm,
                penetration_m=float((tip - rig.p_touch_W) @ rig.n_W),
                saturated=saturated,
            )
        )
    return tuple(rows)
