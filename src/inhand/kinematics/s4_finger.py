"""Kinematics of an s4 finger (Sec. IV.B): tip position, the Jacobian of Eq. 15, resolved motion
rate control (Eq. 14) and the sensor frame of Eq. 16.

One finger: joint 1 about y of its base frame F (which sits fixed in the arm's hand frame h),
then link l2 along x_1 to joint 2, joints 2 and 3 about z (parallel), links l3 and l4 along x;
the dome centre is l4 along x_3 of the last link frame 3. This is the structure Eq. 15 implies:
with R = R_W3 its columns are -R_3 (l2 + l3 c2 + l4 c23), l3 (R_1 s3 + R_2 c3) + R_2 l4 and
R_2 l4 (R_i the i-th column of R). The sensor frame S of the dome turns frame 3 by 90 deg about y
(Eq. 16): z_S = x_3, the fingertip's pointing direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError

__all__ = [
    "R_3S",
    "S4FingerGeometry",
    "finger_frame3",
    "finger_jacobian_W",
    "finger_tip_F",
    "rmrc_joint_rates",
]

FloatArray = NDArray[np.float64]

R_3S = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
"""Eq. 16: the dome's sensor frame S in the last link frame 3 (90 deg about y)."""
R_3S.setflags(write=False)


@dataclass(frozen=True, kw_only=True)
class S4FingerGeometry:
    """One finger's lengths (s4 gives none; ours are a 2-finger gripper's).

    Attributes:
        l2_m: joint 1 to joint 2 along x_1, m.
        l3_m: joint 2 to joint 3, m.
        l4_m: joint 3 to the dome centre, m.
    """

    l2_m: float = 0.012
    l3_m: float = 0.05
    l4_m: float = 0.03

    def __post_init__(self) -> None:
        check_fields(self, positive=("l2_m", "l3_m", "l4_m"))


def _ry(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _q3(q: ArrayLike) -> tuple[float, float, float]:
    a = np.asarray(q, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"a finger has 3 joints: need 3 finite angles (rad), got {a.tolist()}")
    return float(a[0]), float(a[1]), float(a[2])


def finger_tip_F(geo: S4FingerGeometry, q: ArrayLike) -> FloatArray:
    """The dome centre in the finger's base frame F, m, at q = (theta1, theta2, theta3) rad."""
    t1, t2, t3 = _q3(q)
    reach = geo.l2_m + geo.l3_m * math.cos(t2) + geo.l4_m * math.cos(t2 + t3)
    h = geo.l3_m * math.sin(t2) + geo.l4_m * math.sin(t2 + t3)
    c1, s1 = math.cos(t1), math.sin(t1)
    return np.array([c1 * reach, h, -s1 * reach])


def finger_frame3(q: ArrayLike) -> FloatArray:
    """R_F3: the last link frame 3 in F, 3x3."""
    t1, t2, t3 = _q3(q)
    return _ry(t1) @ _rz(t2 + t3)


def finger_jacobian_W(geo: S4FingerGeometry, q: ArrayLike, R_W3: ArrayLike) -> FloatArray:
    """Eq. 15: d p_tip / d q in the workspace W, 3x3, with R = R_W3 (frame 3 in W)."""
    _, t2, t3 = _q3(q)
    R = np.asarray(R_W3, dtype=float)
    reach = geo.l2_m + geo.l3_m * math.cos(t2) + geo.l4_m * math.cos(t2 + t3)
    s3, c3 = math.sin(t3), math.cos(t3)
    J = np.empty((3, 3))
    J[:, 0] = -R[:, 2] * reach
    J[:, 1] = geo.l3_m * (R[:, 0] * s3 + R[:, 1] * c3) + R[:, 1] * geo.l4_m
    J[:, 2] = R[:, 1] * geo.l4_m
    return J


def rmrc_joint_rates(J: ArrayLike, v_W: ArrayLike, damping_m: float = 1e-3) -> FloatArray:
    """Eq. 14: theta_dot = J^-1 r_dot (rad/s) for a tip velocity r_dot (m/s).

    Damped near a singularity (J^T (J J^T + lambda^2 I)^-1 with lambda ``damping_m``, m): away
    from one it equals J^-1 to within (lambda / sigma_min)^2.
    """
    Ja = np.asarray(J, dtype=float)
    v = np.asarray(v_W, dtype=float)
    A = Ja @ Ja.T + (damping_m * damping_m) * np.eye(3)
    return np.asarray(Ja.T @ np.linalg.solve(A, v))
