"""The planar start pose from a 6D pose measurement, and its covariance (first order)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError, SensorError
from inhand.estimation.start_pose import StartPoseSource, planar_start_pose
from inhand.sensors.readings import PoseMeasurement
from inhand.spatial.se2 import wrap_angle

# a tracker frame A, tilted 20 deg and turned, 1.3 m up
X_WA = np.eye(4)
X_WA[:3, :3] = Rotation.from_euler("xyz", [np.pi - 0.35, 0.1, 0.8]).as_matrix()
X_WA[:3, 3] = [0.2, -0.1, 1.3]
COV_A = np.diag([3e-4, 2e-4, 6e-4, 2e-3, 3e-3, 4e-3]) ** 2
SOURCE = StartPoseSource(X_WA=X_WA, cov_A=COV_A)
X_WB = np.eye(4)  # a level marker frame over the object at (0.03, 0.36), heading 0.4 rad
X_WB[:3, :3] = Rotation.from_euler("z", 0.4).as_matrix()
X_WB[:3, 3] = [0.03, 0.36, 0.015]


def _reading(e_A: np.ndarray | None = None) -> PoseMeasurement:
    X_AB = np.linalg.inv(X_WA) @ X_WB
    p, R = X_AB[:3, 3], X_AB[:3, :3]
    if e_A is not None:
        p, R = p + e_A[:3], Rotation.from_rotvec(e_A[3:]).as_matrix() @ R
    return PoseMeasurement(
        t=0.9, p_AB=p, quat_AB=Rotation.from_matrix(R).as_quat(scalar_first=True)
    )


def test_an_exact_reading_gives_the_planar_pose() -> None:
    start = planar_start_pose(_reading(), SOURCE)
    np.testing.assert_allclose(start.pose, [0.03, 0.36, 0.4], atol=1e-12)
    assert start.t == 0.9


def test_the_covariance_matches_monte_carlo() -> None:
    rng = np.random.default_rng(0)
    errs = []
    for e in rng.multivariate_normal(np.zeros(6), COV_A, size=4000):
        p = planar_start_pose(_reading(e), SOURCE).pose - [0.03, 0.36, 0.4]
        p[2] = float(wrap_angle(p[2]))
        errs.append(p)
    cov = planar_start_pose(_reading(), SOURCE).cov
    std = np.sqrt(np.diag(cov))
    sample = np.cov(np.array(errs), rowvar=False) / np.outer(std, std)
    # in units of the predicted std: 4000 samples estimate each entry to about +-0.02
    np.testing.assert_allclose(sample, cov / np.outer(std, std), atol=0.06)
    # the depth axis (A's z, tilted) leaks into the plane: the covariance is not diagonal
    assert abs(cov[0, 1]) > 0.05 * std[0] * std[1]


def test_bad_readings_and_sources_are_refused() -> None:
    with pytest.raises(SensorError, match="invalid"):
        planar_start_pose(
            PoseMeasurement(t=0.0, valid=False, p_AB=np.zeros(3), quat_AB=np.eye(4)[0]), SOURCE
        )
    with pytest.raises(SensorError, match="not unit"):
        planar_start_pose(PoseMeasurement(t=0.0, p_AB=np.zeros(3), quat_AB=np.ones(4)), SOURCE)
    with pytest.raises(ConfigError, match="orthonormal"):
        StartPoseSource(X_WA=np.diag([2.0, 1.0, 1.0, 1.0]), cov_A=COV_A)
    with pytest.raises(ConfigError, match="cov_A"):
        StartPoseSource(X_WA=np.eye(4), cov_A=-COV_A)
