"""Joint position encoders (the Allegro's potentiometers, s1 Sec. III).

Pipeline: true joint positions -> :class:`GaussianNoise` -> :class:`Quantize` ->
:class:`SampleAndDelay`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError, SensorError
from inhand.sensors.readings import JointState
from inhand.sensors.sampled import SampledSensor, element_id
from inhand.sensors.stages import GaussianNoise, Quantize, Sample

__all__ = ["ALLEGRO_ENCODER_RESOLUTION_RAD", "JointEncoder", "JointEncoderConfig"]

FloatArray = NDArray[np.float64]

ALLEGRO_ENCODER_RESOLUTION_RAD = math.radians(0.002)
"""Allegro joint potentiometer resolution, 0.002 deg (s1 Sec. III), in rad."""


@dataclass(frozen=True, kw_only=True)
class JointEncoderConfig:
    """Encoders on a set of hinge joints.

    Attributes:
        joint_names: MuJoCo hinge joint names, in the order of the reading's ``q``.
        name: sensor name, for logs.
        resolution_rad: quantisation step, rad (default 0.002 deg, s1 Sec. III).
        noise_std_rad: per-joint white-noise std, rad (default 0: s1 reports none).
        rate_hz: output rate, Hz. Default 333 Hz: the Allegro's CAN position stream (3 ms;
            FACTS "Field rates", host loop 333-500 Hz); must not exceed the physics rate.
        delay_s: latency from sampling to delivery, s (default 0).
    """

    joint_names: tuple[str, ...]
    name: str = "joints"
    resolution_rad: float = ALLEGRO_ENCODER_RESOLUTION_RAD
    noise_std_rad: float = 0.0
    rate_hz: float = 333.0
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        names = tuple(self.joint_names)
        if not names or len(set(names)) != len(names):
            raise ConfigError(f"joint_names must be non-empty and unique, got {names!r}")
        object.__setattr__(self, "joint_names", names)
        check_fields(
            self, positive=("resolution_rad", "rate_hz"), non_negative=("noise_std_rad", "delay_s")
        )


class JointEncoder(SampledSensor[JointEncoderConfig, FloatArray, JointState]):
    """Joint encoders on a compiled model; stateful only through its sample queue.

    Args:
        config: the encoder configuration.
        model: the compiled model; joint names are resolved here.

    Raises:
        SensorError: an unknown joint (the message lists the joints that exist), a joint that
            is not a hinge, or a rate above the physics rate.
    """

    def __init__(self, config: JointEncoderConfig, model: mujoco.MjModel) -> None:
        adr = []
        for name in config.joint_names:
            j = element_id(model, "joint", name)
            if int(model.jnt_type[j]) != int(mujoco.mjtJoint.mjJNT_HINGE):
                raise SensorError(f"joint {name!r} is not a hinge; encoders read hinge joints")
            adr.append(int(model.jnt_qposadr[j]))
        self.qpos_adr = np.asarray(adr, dtype=int)
        contiguous = adr == list(range(adr[0], adr[0] + len(adr)))
        self._span = slice(adr[0], adr[0] + len(adr)) if contiguous else None  # no index array
        super().__init__(config, model, rate_hz=config.rate_hz, delay_s=config.delay_s)
        self._noise = GaussianNoise(config.noise_std_rad)
        self._quantize = Quantize(config.resolution_rad)
        self._silent = config.noise_std_rad == 0.0
        self._resolution = float(config.resolution_rad)

    def ideal_q(self, data: mujoco.MjData) -> FloatArray:
        """Ground truth joint positions, rad, in the config's order."""
        if self._span is not None:
            return np.array(data.qpos[self._span], dtype=float)
        return np.asarray(data.qpos[self.qpos_adr], dtype=float)

    def _take(self, data: mujoco.MjData, rng: np.random.Generator) -> FloatArray:
        """One sample's positions with their noise (drawn now, in the plant's order).

        The quantiser, which draws nothing, runs when the sample is delivered
        (:meth:`_make`): the encoders sample at up to the physics rate, the controller reads
        one sample in several, so the rest are never quantised.
        """
        q = self.ideal_q(data)
        return q if self._silent else self._noise(q, rng)

    skippable = True  # the noise is one draw per joint, whatever the state

    def _skip_draws(self, rng: np.random.Generator) -> None:
        self._noise.skip((len(self.qpos_adr),), rng)

    def _make(self, sample: Sample[FloatArray]) -> JointState:
        """The delivered reading: the quantiser's res * rint(q / res) in floats (Python's
        round is half-to-even as rint is, res times the integer is res times its float, and a
        zero keeps the sign rint gives it: the same bits, a test holds them), on the sample's
        own finite values; a non-finite sample goes through the stage."""
        res, values = self._resolution, sample.value.tolist()
        if math.isfinite(sum(values)):
            q = np.array([res * (round(x) or x * 0.0) for x in (v / res for v in values)])
        else:
            q = self._quantize(sample.value)
        q.setflags(write=False)  # this reading's own array: handed out as it is
        return JointState(t=sample.t, q=q, names=self.config.joint_names)

    def _invalid(self, t: float) -> JointState:
        names = self.config.joint_names
        return JointState(t=t, valid=False, q=np.zeros(len(names)), names=names)
