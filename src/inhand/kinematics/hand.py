"""A multi-fingered hand's kinematic model as the controller knows it: chains and fingertips.

This is robot knowledge (what the manufacturer publishes), never object knowledge. Robot modules
in ``inhand.models.hands`` build it from their constants.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.errors import ConfigError, ModelError
from inhand.kinematics.chain import SerialChain

__all__ = ["FingerKind", "FingerKinematics", "HandKinematics"]

FloatArray = NDArray[np.float64]


class FingerKind(enum.Enum):
    """Which closed-form IK structure a finger has.

    FINGER: j0 rotates the working plane about the finger's long axis (z), then flexion joints
        about y lie in that plane (Allegro index / middle / ring).
    THUMB: one extra leading joint (abduction) before a FINGER-like chain; the closed-form IK
        keeps it at its current value and solves the rest for position only (s1 Sec. III).
    """

    FINGER = "finger"
    THUMB = "thumb"


@dataclass(frozen=True, kw_only=True)
class FingerKinematics:
    """One finger: its chain from the palm frame {W} and its fingertip sensor geometry.

    Attributes:
        name: finger name (``"index"``, ``"middle"``, ``"ring"``, ``"thumb"``).
        kind: the IK structure.
        chain: the chain from {W} to the distal link frame L.
        joint_indices: positions of this finger's joints in the hand's joint vector.
        tip_center_L: centre of the hemispherical fingertip sensor in L, m, shape (3,).
        tip_radius: radius of the fingertip sensor's dome, m.
        sensor: name of the fingertip force sensor (key in ``Observation.readings``).
    """

    name: str
    kind: FingerKind
    chain: SerialChain
    joint_indices: tuple[int, ...]
    tip_center_L: FloatArray
    tip_radius: float
    sensor: str

    def __post_init__(self) -> None:
        if len(self.joint_indices) != self.chain.dof:
            raise ConfigError(
                f"finger {self.name}: {len(self.joint_indices)} joint indices for a chain of "
                f"{self.chain.dof} joints"
            )
        if self.tip_radius <= 0:
            raise ConfigError(f"finger {self.name}: tip_radius must be > 0, got {self.tip_radius}")


@dataclass(frozen=True, kw_only=True)
class HandKinematics:
    """The whole hand: fingers and the joint vector's layout.

    Attributes:
        name: hand name.
        joint_names: every actuated joint, in the order of the hand's joint vector.
        fingers: the fingers.
        servo_stiffness_nm_per_rad: proportional gain of the joint position servos, N m/rad
            (the fingertip's stiffness follows from it through the Jacobian).
        tip_compliance_m_per_n: compliance of the fingertip pad itself, m/N.
    """

    name: str
    joint_names: tuple[str, ...]
    fingers: tuple[FingerKinematics, ...]
    servo_stiffness_nm_per_rad: float = 10.0
    tip_compliance_m_per_n: float = 1.3e-4

    @property
    def n_joints(self) -> int:
        """Length of the hand's joint vector."""
        return len(self.joint_names)

    @property
    def lower(self) -> FloatArray:
        """Lower joint limits in joint-vector order, rad."""
        out = np.empty(self.n_joints)
        for f in self.fingers:
            out[list(f.joint_indices)] = f.chain.lower
        return out

    @property
    def upper(self) -> FloatArray:
        """Upper joint limits in joint-vector order, rad."""
        out = np.empty(self.n_joints)
        for f in self.fingers:
            out[list(f.joint_indices)] = f.chain.upper
        return out

    def finger(self, name: str) -> FingerKinematics:
        """The finger called ``name``; raises ModelError listing the fingers that exist."""
        for f in self.fingers:
            if f.name == name:
                return f
        raise ModelError(f"hand {self.name} has no finger {name!r}; it has {self.finger_names}")

    @property
    def finger_names(self) -> tuple[str, ...]:
        """Names of the fingers, in order."""
        return tuple(f.name for f in self.fingers)
