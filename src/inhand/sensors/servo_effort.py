"""Servo torque from motor current, as a position-controlled Dynamixel reports it (LEAP hand).

A LEAP hand has no joint torque sensors, but each Dynamixel reports its present current, and the
current of a position servo is its torque, tau = kp (q_ref - q) - kv qdot (saturated at its
limit), over the motor's torque constant. That is what s3's force estimate has to come from on
the real hand (FACTS, "The s3 method in MuJoCo").

Pipeline: ideal servo torque from the actuator's own law (its ctrl, the joint's q and qdot) ->
current I = tau / k_t -> :class:`GaussianNoise` -> :class:`Quantize` (the current register's
step) -> back to torque -> :class:`SampleAndDelay`.

The ideal torque is computed from the model's actuator parameters, so it is exactly MuJoCo's
``qfrc_actuator`` at the state the physics step leaves (a test holds them equal); it reads
position servos only: a joint transmission on a hinge, fixed gain, affine bias, no activation
dynamics (``set_to_position``, :func:`~inhand.models.servos.add_position_servo`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError, SensorError
from inhand.sensors.readings import JointEffort
from inhand.sensors.sampled import SampledSensor, element_id
from inhand.sensors.stages import GaussianNoise, Quantize, Sample, read_only

__all__ = [
    "DEFAULT_CURRENT_NOISE_STD_A",
    "XC330_CURRENT_RESOLUTION_A",
    "XC330_TORQUE_CONSTANT_NM_PER_A",
    "ServoEffortConfig",
    "ServoEffortSensor",
]

FloatArray = NDArray[np.float64]

XC330_CURRENT_RESOLUTION_A = 1e-3
"""Present Current register step of the Dynamixel XC330-M288-T, 1.0 mA (ROBOTIS e-Manual,
XC330-M288-T control table, address 126)."""
XC330_TORQUE_CONSTANT_NM_PER_A = 0.93 / 1.80
"""Torque per ampere of the XC330-M288-T at the output shaft, N m/A: its stall point, 0.93 N m at
1.80 A and 5 V (ROBOTIS e-Manual specifications), i.e. 0.52 N m/A with the gearbox's
efficiency at stall included."""
DEFAULT_CURRENT_NOISE_STD_A = 5e-3
"""Default white noise of a current sample, A: our assumption (:class:`ServoEffortConfig`)."""


@dataclass(frozen=True, kw_only=True)
class ServoEffortConfig:
    """The current readings of a set of position servos.

    Attributes:
        actuators: MuJoCo position actuators, in the order of the reading's ``tau``.
        name: sensor name, the key of its reading.
        torque_constant_nm_per_a: k_t, output torque per ampere, N m/A (default the
            XC330-M288-T's stall ratio, 0.52 N m/A).
        current_resolution_a: current register step, A (default 1 mA, the XC330's).
        current_noise_std_a: white noise on each current sample, A. Default 5 mA: our
            assumption, not a datasheet figure (ROBOTIS publishes none): a few register steps
            for shunt and ADC noise and the PWM ripple the sampled current carries, ~2.6 mN m.
            It does not model gearbox friction, which on a real servo adds a load-dependent
            offset (calibrate it with the no-contact bias tau_0 of the force estimate).
        rate_hz: output rate, Hz. Default 30 Hz: a LEAP hand reads position, velocity and
            current together at <= 30 Hz (FACTS, "LEAP hand right"); at most the physics rate.
        delay_s: latency from sampling to delivery, s (default 0).
    """

    actuators: tuple[str, ...]
    name: str = "servo_effort"
    torque_constant_nm_per_a: float = XC330_TORQUE_CONSTANT_NM_PER_A
    current_resolution_a: float = XC330_CURRENT_RESOLUTION_A
    current_noise_std_a: float = DEFAULT_CURRENT_NOISE_STD_A
    rate_hz: float = 30.0
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        names = tuple(self.actuators)
        if not names or len(set(names)) != len(names):
            raise ConfigError(
                f"ServoEffortConfig.actuators must be non-empty and unique, got {names!r}"
            )
        object.__setattr__(self, "actuators", names)
        check_fields(
            self,
            positive=("torque_constant_nm_per_a", "current_resolution_a", "rate_hz"),
            non_negative=("current_noise_std_a", "delay_s"),
        )


@dataclass(frozen=True)
class _ServoLaw:
    """Per actuator, in the config's order: its id, its joint's addresses and its affine law."""

    ids: NDArray[np.int_]
    qpos_adr: NDArray[np.int_]
    dof_adr: NDArray[np.int_]
    gear: FloatArray
    gain: FloatArray
    bias: FloatArray  # (n, 3): b0 + b1 length + b2 velocity
    ctrl_range: FloatArray  # (n, 2), +-inf where unlimited
    force_range: FloatArray  # (n, 2), +-inf where unlimited
    joint_range: FloatArray  # (n, 2): the joint's actuator-force limit, +-inf where none


def _servo_law(model: mujoco.MjModel, names: tuple[str, ...]) -> _ServoLaw:
    ids = [element_id(model, "actuator", n) for n in names]
    joints = [int(model.actuator_trnid[a, 0]) for a in ids]
    for a, j, n in zip(ids, joints, names, strict=True):
        position_servo = (
            int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT)
            and int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE)
            and int(model.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED)
            and int(model.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_AFFINE)
            and int(model.actuator_dyntype[a]) == int(mujoco.mjtDyn.mjDYN_NONE)
        )
        if not position_servo:
            raise SensorError(
                f"actuator {n!r} is not a position servo on a hinge (joint transmission, fixed "
                "gain, affine bias, no dynamics); its current cannot be read this way"
            )

    def limits(flags: NDArray[np.uint8], ranges: FloatArray) -> FloatArray:
        inf = np.array([-np.inf, np.inf])
        return np.array([r if f else inf for f, r in zip(flags, ranges, strict=True)])

    return _ServoLaw(
        ids=np.array(ids),
        qpos_adr=np.array([model.jnt_qposadr[j] for j in joints]),
        dof_adr=np.array([model.jnt_dofadr[j] for j in joints]),
        gear=np.array([model.actuator_gear[a, 0] for a in ids]),
        gain=np.array([model.actuator_gainprm[a, 0] for a in ids]),
        bias=np.array([model.actuator_biasprm[a, :3] for a in ids]),
        ctrl_range=limits(model.actuator_ctrllimited[ids], model.actuator_ctrlrange[ids]),
        force_range=limits(model.actuator_forcelimited[ids], model.actuator_forcerange[ids]),
        joint_range=limits(model.jnt_actfrclimited[joints], model.jnt_actfrcrange[joints]),
    )


class ServoEffortSensor(SampledSensor[ServoEffortConfig, tuple[FloatArray, bool], JointEffort]):
    """Present-current torque readings of position servos; stateful only through its queue.

    Args:
        config: the sensor's configuration.
        model: the compiled model; actuator names are resolved here.

    Raises:
        SensorError: an unknown actuator (the message names similar ones), one that is not a
            position servo on a hinge, or a rate above the physics rate.
    """

    def __init__(self, config: ServoEffortConfig, model: mujoco.MjModel) -> None:
        self._law = _servo_law(model, config.actuators)
        self.joint_names = tuple(
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, int(model.actuator_trnid[a, 0]))
            for a in self._law.ids
        )
        super().__init__(config, model, rate_hz=config.rate_hz, delay_s=config.delay_s)
        self._noise = GaussianNoise(config.current_noise_std_a)
        self._quantize = Quantize(config.current_resolution_a)

    def ideal_tau(self, data: mujoco.MjData) -> tuple[FloatArray, bool]:
        """(torque on each joint, N m; any servo at a limit): the actuator's law at the state
        in ``data``, ctrl clamped to its range, force to its limits."""
        law = self._law
        ctrl = np.clip(data.ctrl[law.ids], law.ctrl_range[:, 0], law.ctrl_range[:, 1])
        length = law.gear * data.qpos[law.qpos_adr]
        velocity = law.gear * data.qvel[law.dof_adr]
        force = (
            law.gain * ctrl + law.bias[:, 0] + law.bias[:, 1] * length + law.bias[:, 2] * velocity
        )
        clamped = np.clip(force, law.force_range[:, 0], law.force_range[:, 1])
        tau = law.gear * clamped
        tau_joint = np.clip(tau, law.joint_range[:, 0], law.joint_range[:, 1])
        saturated = bool(np.any(clamped != force) or np.any(tau_joint != tau))
        return np.asarray(tau_joint, dtype=float), saturated

    def _take(self, data: mujoco.MjData, rng: np.random.Generator) -> tuple[FloatArray, bool]:
        """One sample: the ideal torque as current, noise, the register's step, as torque."""
        tau, saturated = self.ideal_tau(data)
        k_t = self.config.torque_constant_nm_per_a
        current = self._quantize(self._noise(tau / k_t, rng))
        return k_t * current, saturated

    def _invalid(self, t: float) -> JointEffort:
        names = self.joint_names
        return JointEffort(t=t, valid=False, tau=np.zeros(len(names)), names=names)

    def _make(self, sample: Sample[tuple[FloatArray, bool]]) -> JointEffort:
        tau, saturated = sample.value
        return JointEffort(
            t=sample.t, tau=read_only(tau), names=self.joint_names, saturated=saturated
        )
