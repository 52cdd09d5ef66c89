"""Checks every per-tick pose IK of the KUKA pair must pass (the numpy one and the mink one)."""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from inhand.models.arms.kuka_pair import OPEN_POSE
from inhand.spatial.rotations import rotation_angle

FloatArray = NDArray[np.float64]
Q_OPEN = np.array(OPEN_POSE)
DT = 0.008  # the s2 control period (125 Hz), s


class PoseIk(Protocol):
    def velocities(self, q: FloatArray, targets: list[FloatArray], dt: float) -> FloatArray: ...

    def tip_poses(self, q: FloatArray) -> list[FloatArray]: ...


def check_still_at_the_current_poses(ik: PoseIk, *, check_rotation: bool) -> None:
    """Targets at the tips' current poses: no motion at the nominal posture, and away from it
    only the slow null-space pull, which leaves the tips where they are."""
    assert np.max(np.abs(ik.velocities(Q_OPEN, ik.tip_poses(Q_OPEN), DT))) < 1e-9
    q = Q_OPEN + np.linspace(-0.1, 0.1, 14)
    X_before = ik.tip_poses(q)
    qdot = ik.velocities(q, X_before, DT)
    assert 1e-3 < np.max(np.abs(qdot)) < 0.02 / DT * 0.1
    for X, X_after in zip(X_before, ik.tip_poses(q + qdot * DT), strict=True):
        assert np.linalg.norm(X_after[:3, 3] - X[:3, 3]) < 1e-7  # the tips stay put
        if check_rotation:
            assert rotation_angle(X_after[:3, :3].T @ X[:3, :3]) < 1e-7
