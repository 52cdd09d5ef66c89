"""The s4 robot as its controllers see it: the arm (Eqs. 3-13) carrying two fingers (Eqs. 14-16),
all in the workspace frame B; no MuJoCo.

Joint vector: arm theta1..3, finger 1 theta1..3, finger 2 theta1..3 (9 angles, rad). Each finger
base frame F_k is fixed in the hand frame h (pose ``X_hF``), so a fingertip in B is
X_Bh(q_arm) X_hF p_F(q_finger), and the R of Eq. 15 is R_Bh R_hF R_F3(q_finger).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError
from inhand.kinematics.s4_arm import S4ArmGeometry, arm_ik, arm_pose
from inhand.kinematics.s4_finger import (
    R_3S,
    S4FingerGeometry,
    finger_frame3,
    finger_jacobian_W,
    finger_tip_F,
)

__all__ = ["S4Kinematics", "finger_base_pose_h"]

FloatArray = NDArray[np.float64]


def finger_base_pose_h(side: float, offset_m: float, spacing_m: float) -> FloatArray:
    """X_hF of a finger (side -1: finger 1 at -z_h, flexing toward +z_h; +1: finger 2), 4x4:
    x_F = x_h, z_F = side * y_h, y_F = z_F x x_F (a turn of -side * 90 deg about x_h)."""
    if side not in (-1.0, 1.0):
        raise ConfigError(f"side must be -1 or +1, got {side!r}")
    a = -side * math.pi / 2
    c, s = math.cos(a), math.sin(a)
    X = np.eye(4)
    X[:3, :3] = [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
    X[:3, 3] = (offset_m, 0.0, side * spacing_m / 2)
    return X


@dataclass(frozen=True, kw_only=True)
class S4Kinematics:
    """Arm and fingers of the s4 robot (module docstring).

    Attributes:
        arm: the arm's lengths and IK branch.
        finger: each finger's lengths.
        X_hF: per finger (``"f1"``, ``"f2"``), its base frame in the hand frame, 4x4.
        lower / upper: joint limits, rad, joint-vector order (9).
    """

    arm: S4ArmGeometry
    finger: S4FingerGeometry
    X_hF: dict[str, FloatArray]
    lower: FloatArray
    upper: FloatArray
    fingers: tuple[str, ...] = field(default=("f1", "f2"))

    def __post_init__(self) -> None:
        if tuple(self.X_hF) != self.fingers:
            raise ConfigError(f"X_hF must name the fingers {self.fingers}, got {tuple(self.X_hF)}")
        for name in ("lower", "upper"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != (9,):
                raise ConfigError(f"S4Kinematics.{name} must hold 9 limits, got {a.shape}")
            object.__setattr__(self, name, a)

    def finger_slice(self, finger: str) -> slice:
        """Where ``finger``'s three angles sit in the joint vector."""
        k = self.fingers.index(finger)
        return slice(3 + 3 * k, 6 + 3 * k)

    def hand_pose_B(self, q: ArrayLike) -> FloatArray:
        """X_Bh (Eq. 4) from the full joint vector (only the arm's angles matter), 4x4."""
        return arm_pose(self.arm, np.asarray(q, dtype=float)[:3])

    def hand_ik(self, p_Bh: ArrayLike, theta1_hint: float = 0.0) -> tuple[float, float, float]:
        """Arm angles putting the hand frame's origin at ``p_Bh`` (Eqs. 5-13), rad; ConfigError
        when the target is out of reach."""
        sol = arm_ik(self.arm, p_Bh, theta1_hint)
        if not sol.reachable:
            raise ConfigError(
                f"hand target {np.round(np.asarray(p_Bh, dtype=float), 4).tolist()} m is out of "
                f"the arm's reach ({self.arm.l1_m + self.arm.l2_m:.3f} m)"
            )
        return sol.q

    def tip_B(self, finger: str, q: ArrayLike) -> FloatArray:
        """The dome centre of ``finger`` in B, m."""
        qa = np.asarray(q, dtype=float)
        X = self.hand_pose_B(qa) @ self.X_hF[finger]
        return np.asarray(
            X[:3, :3] @ finger_tip_F(self.finger, qa[self.finger_slice(finger)]) + X[:3, 3]
        )

    def R_B3(self, finger: str, q: ArrayLike) -> FloatArray:
        """The last link frame 3 of ``finger`` in B (the R of Eq. 15), 3x3."""
        qa = np.asarray(q, dtype=float)
        R_Bh = self.hand_pose_B(qa)[:3, :3]
        return np.asarray(
            R_Bh @ self.X_hF[finger][:3, :3] @ finger_frame3(qa[self.finger_slice(finger)])
        )

    def R_BS(self, finger: str, q: ArrayLike) -> FloatArray:
        """The dome's sensor frame S in B (Eq. 16), 3x3."""
        return self.R_B3(finger, q) @ R_3S

    def finger_jacobian_B(self, finger: str, q: ArrayLike) -> FloatArray:
        """Eq. 15 in B: d tip_B / d (finger's three angles), 3x3."""
        qa = np.asarray(q, dtype=float)
        return finger_jacobian_W(self.finger, qa[self.finger_slice(finger)], self.R_B3(finger, qa))
