"""Kinematics of the s4 arm (Sec. IV.A): DH Table 1, forward kinematics Eqs. 3-4, closed-form IK
Eqs. 5-13. Plain floats: one solve is a few microseconds.

Frames: B is the paper's workspace frame 0 (y up in our world, gravity along -y; the arm's
joints are shoulder theta1 about y, shoulder theta2 and elbow theta3 about the hand's z). Table 1
is in Craig's (modified) DH convention: with it the product of Eq. 3 is exactly the matrix the
paper prints (checked by :func:`arm_pose` against the DH product in the tests).

The paper's Eqs. 9 and 13 print p_y and theta1 with signs that contradict its own Eq. 4
(``P_y = l1 s2 + l2 s23``, ``P_z = -c1 (l1 c2 + l2 c23)``). This module follows Eq. 4: with
k1 = l1 + l2 c3 and k2 = -l2 s3 (Eq. 8) the reach rho = k1 c2 + k2 s2 and P_y = k1 s2 - k2 c2,
so theta2 = atan2(P_y, rho) + atan2(k2, k1) and theta1 = atan2(P_x / rho, -P_z / rho); the
round trip FK(IK(p)) = p is exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError

__all__ = ["ArmIkSolution", "S4ArmGeometry", "arm_ik", "arm_pose", "arm_position", "dh_craig"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class S4ArmGeometry:
    """The arm's link lengths (Table 1) and elbow branch.

    Attributes:
        l1_m: upper link, shoulder to elbow, m (s4 gives no number; ours 0.25).
        l2_m: lower link, elbow to the hand frame h, m (ours 0.2).
        elbow_sign: the sign of sqrt(1 - C^2) in Eq. 7 (+1 or -1): the IK branch.
    """

    l1_m: float = 0.25
    l2_m: float = 0.2
    elbow_sign: int = -1

    def __post_init__(self) -> None:
        check_fields(self, positive=("l1_m", "l2_m"))
        if self.elbow_sign not in (-1, 1):
            raise ConfigError(f"elbow_sign must be +1 or -1, got {self.elbow_sign!r}")


def dh_craig(theta: float, d: float, a: float, alpha: float) -> FloatArray:
    """One row of a DH table in Craig's convention: Rx(alpha) Tx(a) Rz(theta) Tz(d), 4x4."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def arm_position(geo: S4ArmGeometry, q: ArrayLike) -> tuple[float, float, float]:
    """P_arm of Eq. 4: the hand frame's origin in B, m, at q = (theta1, theta2, theta3) rad."""
    t1, t2, t3 = (float(v) for v in np.asarray(q, dtype=float).reshape(3))
    rho = geo.l1_m * math.cos(t2) + geo.l2_m * math.cos(t2 + t3)
    return (
        math.sin(t1) * rho,
        geo.l1_m * math.sin(t2) + geo.l2_m * math.sin(t2 + t3),
        -math.cos(t1) * rho,
    )


def arm_pose(geo: S4ArmGeometry, q: ArrayLike) -> FloatArray:
    """X_Bh of Eqs. 3-4: the hand frame h in B, 4x4, at q (rad)."""
    t1, t2, t3 = (float(v) for v in np.asarray(q, dtype=float).reshape(3))
    s1, c1 = math.sin(t1), math.cos(t1)
    s23, c23 = math.sin(t2 + t3), math.cos(t2 + t3)
    X = np.eye(4)
    X[:3, :3] = [[s1 * c23, -s1 * s23, c1], [s23, c23, 0.0], [-c1 * c23, c1 * s23, s1]]
    X[:3, 3] = arm_position(geo, q)
    return X


@dataclass(frozen=True)
class ArmIkSolution:
    """Eqs. 5-13 for one target.

    Attributes:
        q: (theta1, theta2, theta3), rad.
        reachable: the target lies in the arm's workspace (|C| <= 1 in Eq. 6); otherwise ``q``
            is the stretched (or folded) arm toward it.
        position_error_m: distance from FK(q) to the target, m.
    """

    q: tuple[float, float, float]
    reachable: bool
    position_error_m: float


def arm_ik(
    geo: S4ArmGeometry, p_B: ArrayLike, theta1_hint: float = 0.0, *, reach_sign: int = 1
) -> ArmIkSolution:
    """Closed-form IK of the hand position (Eqs. 5-13, signs per Eq. 4; module docstring).

    Args:
        geo: link lengths and elbow branch.
        p_B: target of the hand frame's origin in B, m, shape (3,).
        theta1_hint: theta1 used where the target lies on the shoulder's y axis (rho = 0: Eq. 13
            is undefined there), rad.
        reach_sign: the sign of the reach rho (+1: theta1 = atan2(P_x, -P_z); -1: the
            shoulder turned half a turn, the arm reaching back over itself).
    """
    px, py, pz = (float(v) for v in np.asarray(p_B, dtype=float).reshape(3))
    if not all(math.isfinite(v) for v in (px, py, pz)):
        raise ConfigError(f"arm target must be finite, got {(px, py, pz)}")
    l1, l2 = geo.l1_m, geo.l2_m
    C = (px * px + py * py + pz * pz - (l1 * l1 + l2 * l2)) / (2.0 * l1 * l2)  # Eq. 6
    reachable = -1.0 <= C <= 1.0
    C = min(1.0, max(-1.0, C))
    t3 = math.atan2(geo.elbow_sign * math.sqrt(1.0 - C * C), C)  # Eq. 7
    k1, k2 = l1 + l2 * math.cos(t3), -l2 * math.sin(t3)  # Eq. 8
    rho_abs = math.hypot(px, pz)
    # Eq. 13 with Eq. 4's signs (the rho > 0 branch); undefined on the shoulder's y axis
    t1 = theta1_hint if rho_abs < 1e-12 else math.atan2(reach_sign * px, -reach_sign * pz)
    rho = math.sin(t1) * px - math.cos(t1) * pz
    t2 = math.atan2(py, rho) + math.atan2(k2, k1)  # Eqs. 9-12 with Eq. 4's signs
    q = (t1, t2, t3)
    p = arm_position(geo, q)
    err = math.dist(p, (px, py, pz))
    return ArmIkSolution(q=q, reachable=reachable, position_error_m=err)
