"""Per-tick tip motion for hands whose fingertips are round: each finger's own position IK.

A round fingertip rolls on the object, so its orientation is not a task (a 4-DOF finger could
not hold one anyway): every target's position is solved by the finger's IK (the Allegro's
closed form) from the current joint angles, and the joint velocities are the difference over
dt, capped in speed per finger (the whole finger's vector scaled, so the tip's direction is
kept). A target out of reach leaves that finger where it is. The
:class:`~inhand.control.visuotactile.TipMotionSolver` of s2's controller on a hand.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from inhand.errors import ConfigError
from inhand.kinematics.hand import FingerKinematics

__all__ = ["TipPositionIk"]

FloatArray = NDArray[np.float64]


class TipPositionIk:
    """Joint velocities placing each fingertip centre at its target's position.

    Args:
        fingers: the fingers, in the order of the targets.
        n_joints: length of the hand's joint vector.
        max_joint_speed_rad_s: the cap on each finger's fastest joint, rad/s (> 0).
    """

    def __init__(
        self,
        fingers: Sequence[FingerKinematics],
        *,
        n_joints: int,
        max_joint_speed_rad_s: float = 2.0,
    ) -> None:
        if not fingers or not max_joint_speed_rad_s > 0:
            raise ConfigError(
                f"need fingers and max_joint_speed_rad_s > 0, got {len(fingers)} fingers and "
                f"{max_joint_speed_rad_s!r}"
            )
        self._fingers = tuple(fingers)
        self._n = int(n_joints)
        self._cap = float(max_joint_speed_rad_s)
        self.unreachable = 0
        """Targets out of reach so far (their finger was held)."""

    def velocities(
        self, q: FloatArray, targets_X_BT: Sequence[FloatArray], dt: float
    ) -> FloatArray:
        """qdot (n_joints,), rad/s: each finger toward its target position in dt."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self._n,) or len(targets_X_BT) != len(self._fingers) or not dt > 0:
            raise ConfigError(
                f"need q of {self._n} joints, {len(self._fingers)} targets and dt > 0; got "
                f"{q.shape}, {len(targets_X_BT)}, {dt!r}"
            )
        qdot = np.zeros(self._n)
        for finger, X in zip(self._fingers, targets_X_BT, strict=True):
            idx = list(finger.joint_indices)
            res = finger.ik(np.asarray(X, dtype=float)[:3, 3], q[idx])
            if not res.reachable:
                self.unreachable += 1
                continue
            v = (res.q - q[idx]) / dt
            worst = float(np.max(np.abs(v)))
            qdot[idx] = v if worst <= self._cap else v * (self._cap / worst)
        return qdot
