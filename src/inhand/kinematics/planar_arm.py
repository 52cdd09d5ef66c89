"""The planar two-link arm of s5 (Sec. 3, Eq. 8): forward kinematics, Jacobian, closed-form IK.

Frames: the arm moves in the plane frame {W} (the table plane: x, y in the plane, z out of it).
Its base (the shoulder axis) sits at ``base_W``; the shoulder angle ``q[0]`` is measured from
W's x axis, the elbow angle ``q[1]`` from link 1. The hand frame H sits at the end of link 2 (the
disc hand's centre) with its x axis along link 2, so (Eq. 8, base at the origin)

    p_WH = [l1 cos q_sh + l2 cos(q_sh + q_el), l1 sin q_sh + l2 sin(q_sh + q_el)],
    theta_WH = q_sh + q_el.

Structure only: functions take ``(arm, q)`` and keep no state. Poses are planar [x, y, theta]
(m, m, rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError

__all__ = [
    "PlanarArm",
    "PlanarIKResult",
    "planar_arm_ik",
    "planar_arm_jacobian",
    "planar_arm_pose",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class PlanarArm:
    """A planar 2R arm.

    Attributes:
        l1_m: shoulder-to-elbow length, m (> 0).
        l2_m: elbow-to-hand-centre length, m (> 0).
        base_W: shoulder axis position in the plane frame {W}, m, (x, y).
        lower: joint lower limits (shoulder, elbow), rad.
        upper: joint upper limits (shoulder, elbow), rad.
        elbow_sign: +1 or -1, the IK branch used by default (sign of the elbow angle).
    """

    l1_m: float = 0.3
    l2_m: float = 0.3
    base_W: tuple[float, float] = (0.0, 0.0)
    lower: tuple[float, float] = (-math.pi, -math.pi)
    upper: tuple[float, float] = (math.pi, math.pi)
    elbow_sign: int = 1

    def __post_init__(self) -> None:
        check_fields(self, positive=("l1_m", "l2_m"))
        if len(self.base_W) != 2 or not all(math.isfinite(v) for v in self.base_W):
            raise ConfigError(f"base_W must be two finite numbers (m), got {self.base_W!r}")
        if len(self.lower) != 2 or len(self.upper) != 2:
            raise ConfigError(f"lower/upper need 2 values, got {self.lower!r}, {self.upper!r}")
        if not all(lo < hi for lo, hi in zip(self.lower, self.upper, strict=True)):
            raise ConfigError(f"each lower limit must be < its upper: {self.lower} vs {self.upper}")
        if self.elbow_sign not in (-1, 1):
            raise ConfigError(f"elbow_sign must be +1 or -1, got {self.elbow_sign}")

    @property
    def reach_m(self) -> float:
        """Largest base-to-hand distance, m."""
        return self.l1_m + self.l2_m


def _q2(q: FloatArray | tuple[float, float]) -> tuple[float, float]:
    a = np.asarray(q, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"q must be 2 finite joint angles (rad), got {q!r}")
    return float(a[0]), float(a[1])


def planar_arm_pose(arm: PlanarArm, q: FloatArray | tuple[float, float]) -> FloatArray:
    """Hand pose [x, y, theta] in {W} (m, m, rad), Eq. 8 shifted to the arm's base."""
    q1, q2 = _q2(q)
    s = q1 + q2
    return np.array(
        [
            arm.base_W[0] + arm.l1_m * math.cos(q1) + arm.l2_m * math.cos(s),
            arm.base_W[1] + arm.l1_m * math.sin(q1) + arm.l2_m * math.sin(s),
            math.atan2(math.sin(s), math.cos(s)),
        ]
    )


def planar_arm_jacobian(arm: PlanarArm, q: FloatArray | tuple[float, float]) -> FloatArray:
    """d[x, y, theta]/dq of the hand pose, (3, 2): rows x, y (m/rad), theta (rad/rad)."""
    q1, q2 = _q2(q)
    s = q1 + q2
    return np.array(
        [
            [-arm.l1_m * math.sin(q1) - arm.l2_m * math.sin(s), -arm.l2_m * math.sin(s)],
            [arm.l1_m * math.cos(q1) + arm.l2_m * math.cos(s), arm.l2_m * math.cos(s)],
            [1.0, 1.0],
        ]
    )


@dataclass(frozen=True, kw_only=True)
class PlanarIKResult:
    """Closed-form IK of the hand centre.

    Attributes:
        q: joint angles (shoulder, elbow), rad; the nearest reachable point's when unreachable.
        reachable: True when the point is inside the annulus of reach and the joint limits.
        position_error_m: distance from the asked point to the point ``q`` reaches, m.
    """

    q: FloatArray
    reachable: bool
    position_error_m: float


def planar_arm_ik(
    arm: PlanarArm, p_WH: FloatArray | tuple[float, float], *, elbow_sign: int | None = None
) -> PlanarIKResult:
    """Joint angles that put the hand centre at ``p_WH`` (closed form, law of cosines).

    Args:
        arm: the arm.
        p_WH: hand-centre target in {W}, m, (2,).
        elbow_sign: +1 / -1 branch (sign of the elbow angle); default ``arm.elbow_sign``.

    An unreachable distance is clamped to the reach annulus (``reachable`` False, the error
    says how far off); angles outside the limits also give ``reachable`` False.
    """
    p = np.asarray(p_WH, dtype=float)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise ConfigError(f"p_WH must be 2 finite numbers (m), got {p_WH!r}")
    sign = arm.elbow_sign if elbow_sign is None else elbow_sign
    if sign not in (-1, 1):
        raise ConfigError(f"elbow_sign must be +1 or -1, got {sign}")
    l1, l2 = arm.l1_m, arm.l2_m
    d = p - np.asarray(arm.base_W)
    r = float(np.hypot(d[0], d[1]))
    r_min, r_max = abs(l1 - l2), l1 + l2
    r_c = min(max(r, r_min + 1e-12), r_max)
    c2 = (r_c**2 - l1**2 - l2**2) / (2.0 * l1 * l2)
    q2 = sign * math.acos(min(1.0, max(-1.0, c2)))
    phi = math.atan2(d[1], d[0]) if r > 0 else 0.0
    q1 = phi - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    q1 = math.atan2(math.sin(q1), math.cos(q1))
    q = np.array([q1, q2])
    err = float(np.linalg.norm(planar_arm_pose(arm, q)[:2] - p))
    within = all(lo <= v <= hi for v, lo, hi in zip(q, arm.lower, arm.upper, strict=True))
    return PlanarIKResult(q=q, reachable=bool(err < 1e-9 and within), position_error_m=err)
