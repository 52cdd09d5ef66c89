"""A serial chain's point FK and point Jacobian in plain Python floats, for optimiser inner loops.

The same kinematics as :func:`~inhand.kinematics.chain.forward_kinematics` and
:func:`~inhand.kinematics.chain.point_jacobian` (a test holds them equal), without small-array
numpy calls: a 4-joint finger's tip and Jacobian cost ~40 us here against ~65 us through the
4x4 numpy frames, which matters when SLSQP evaluates them a dozen times per control tick.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from inhand.kinematics.chain import SerialChain

__all__ = ["FloatChain", "float_chain", "jacobian_columns", "transform_point"]

Vec = tuple[float, float, float]
Mat = tuple[Vec, Vec, Vec]
Mat9 = tuple[float, float, float, float, float, float, float, float, float]


def transform_point(R: Sequence[float], o: Sequence[float], p: Sequence[float]) -> Vec:
    """R p + o for a row-major rotation R (9 floats), m."""
    x, y, z = p
    return (
        R[0] * x + R[1] * y + R[2] * z + o[0],
        R[3] * x + R[4] * y + R[5] * z + o[1],
        R[6] * x + R[7] * y + R[8] * z + o[2],
    )


def jacobian_columns(axes: list[Vec], origins: list[Vec], p: Vec) -> list[Vec]:
    """Columns a_i x (p - o_i) of the translational Jacobian of the point p (all in B)."""
    px, py, pz = p
    cols = []
    for (x, y, z), (jx, jy, jz) in zip(axes, origins, strict=True):
        dx, dy, dz = px - jx, py - jy, pz - jz
        cols.append((y * dz - z * dy, z * dx - x * dz, x * dy - y * dx))
    return cols


@dataclass(frozen=True)
class FloatChain:
    """A chain's constants as float tuples, with a point p_L fixed in its last link.

    Attributes:
        joints: per joint (R_PJ, t_PJ (m), axis_J): the joint frame in its parent at q = 0 and
            the unit axis in that frame.
        p_L: the point in the last link frame, m.
    """

    joints: tuple[tuple[Mat, Vec, Vec], ...]
    p_L: Vec
    _turned: tuple[bool, ...] = field(init=False, repr=False, compare=False)

    _aligned: tuple[tuple[int, float], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        identity = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
        turned = tuple(rot != identity for rot, _, _ in self.joints)
        object.__setattr__(self, "_turned", turned)  # joints whose R_PJ is not the identity
        object.__setattr__(self, "_aligned", tuple(_aligned(a) for _, _, a in self.joints))

    @property
    def dof(self) -> int:
        """Number of joints."""
        return len(self.joints)

    def link_frame(
        self, q: list[float], links: list[tuple[Mat9, Vec]] | None = None
    ) -> tuple[Mat9, Vec, list[Vec], list[Vec]]:
        """(R_BL row-major, o_BL (m), per joint its axis a_i and origin o_i in B): the last
        link's frame and the joints' axes at joints q (rad). ``links``, when given, receives
        every link's frame (R_BLi, o_BLi) after its joint, base to tip."""
        r00, r01, r02 = 1.0, 0.0, 0.0
        r10, r11, r12 = 0.0, 1.0, 0.0
        r20, r21, r22 = 0.0, 0.0, 1.0
        ox = oy = oz = 0.0
        axes: list[Vec] = []
        origins: list[Vec] = []
        joints = zip(self.joints, q, self._turned, self._aligned, strict=True)
        for (R_PJ, t_PJ, axis_J), qi, turned, aligned in joints:
            (tx, ty, tz), (ax, ay, az) = t_PJ, axis_J
            ox, oy, oz = (
                r00 * tx + r01 * ty + r02 * tz + ox,
                r10 * tx + r11 * ty + r12 * tz + oy,
                r20 * tx + r21 * ty + r22 * tz + oz,
            )
            # M = R R_PJ: the joint frame in B (R itself where R_PJ is the identity)
            m00, m01, m02 = r00, r01, r02
            m10, m11, m12 = r10, r11, r12
            m20, m21, m22 = r20, r21, r22
            if turned:
                (p00, p01, p02), (p10, p11, p12), (p20, p21, p22) = R_PJ
                m00, m01, m02 = (
                    r00 * p00 + r01 * p10 + r02 * p20,
                    r00 * p01 + r01 * p11 + r02 * p21,
                    r00 * p02 + r01 * p12 + r02 * p22,
                )
                m10, m11, m12 = (
                    r10 * p00 + r11 * p10 + r12 * p20,
                    r10 * p01 + r11 * p11 + r12 * p21,
                    r10 * p02 + r11 * p12 + r12 * p22,
                )
                m20, m21, m22 = (
                    r20 * p00 + r21 * p10 + r22 * p20,
                    r20 * p01 + r21 * p11 + r22 * p21,
                    r20 * p02 + r21 * p12 + r22 * p22,
                )
            origins.append((ox, oy, oz))
            k, sign = aligned
            if k == 2:  # about +-z of the joint frame: R = M R_z(sign q), columns 0 and 1 turn
                s, c = sign * math.sin(qi), math.cos(qi)
                axes.append((sign * m02, sign * m12, sign * m22))
                r00, r01, r02 = c * m00 + s * m01, c * m01 - s * m00, m02
                r10, r11, r12 = c * m10 + s * m11, c * m11 - s * m10, m12
                r20, r21, r22 = c * m20 + s * m21, c * m21 - s * m20, m22
            elif k == 1:  # about +-y: columns 2 and 0 turn
                s, c = sign * math.sin(qi), math.cos(qi)
                axes.append((sign * m01, sign * m11, sign * m21))
                r00, r01, r02 = c * m00 - s * m02, m01, s * m00 + c * m02
                r10, r11, r12 = c * m10 - s * m12, m11, s * m10 + c * m12
                r20, r21, r22 = c * m20 - s * m22, m21, s * m20 + c * m22
            elif k == 0:  # about +-x: columns 1 and 2 turn
                s, c = sign * math.sin(qi), math.cos(qi)
                axes.append((sign * m00, sign * m10, sign * m20))
                r00, r01, r02 = m00, c * m01 + s * m02, c * m02 - s * m01
                r10, r11, r12 = m10, c * m11 + s * m12, c * m12 - s * m11
                r20, r21, r22 = m20, c * m21 + s * m22, c * m22 - s * m21
            else:  # a general axis: Rodrigues about the axis in B, applied on the left of M
                x = m00 * ax + m01 * ay + m02 * az
                y = m10 * ax + m11 * ay + m12 * az
                z = m20 * ax + m21 * ay + m22 * az
                axes.append((x, y, z))
                s, c1 = math.sin(qi), 1.0 - math.cos(qi)
                g00, g01, g02 = 1.0 - c1 * (y * y + z * z), c1 * x * y - s * z, c1 * x * z + s * y
                g10, g11, g12 = c1 * x * y + s * z, 1.0 - c1 * (x * x + z * z), c1 * y * z - s * x
                g20, g21, g22 = c1 * x * z - s * y, c1 * y * z + s * x, 1.0 - c1 * (x * x + y * y)
                (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = (
                    (g0 * m00 + g1 * m10 + g2 * m20, g0 * m01 + g1 * m11 + g2 * m21,
                     g0 * m02 + g1 * m12 + g2 * m22)
                    for g0, g1, g2 in ((g00, g01, g02), (g10, g11, g12), (g20, g21, g22))
                )  # fmt: skip
            if links is not None:
                links.append(((r00, r01, r02, r10, r11, r12, r20, r21, r22), (ox, oy, oz)))
        R = (r00, r01, r02, r10, r11, r12, r20, r21, r22)
        return R, (ox, oy, oz), axes, origins

    def point_and_jacobian(self, q: list[float]) -> tuple[Vec, list[Vec]]:
        """(p_B, columns of J): the point in the base frame (m) and, per joint i, the column
        a_i x (p - o_i) of its translational Jacobian (m/rad), at joints q (rad)."""
        R, o, axes, origins = self.link_frame(q)
        p = transform_point(R, o, self.p_L)
        return p, jacobian_columns(axes, origins, p)

    def point(self, q: list[float]) -> Vec:
        """The point in the base frame at joints q, m."""
        return self.point_and_jacobian(q)[0]


def _aligned(axis: Vec) -> tuple[int, float]:
    """(k, sign) for a joint axis along +-e_k of its frame, (-1, 0.0) for any other axis."""
    for k in range(3):
        if all(v == (1.0 if i == k else 0.0) for i, v in enumerate(map(abs, axis))):
            return k, math.copysign(1.0, axis[k])
    return -1, 0.0


def _vec(a: ArrayLike) -> Vec:
    x, y, z = (float(v) for v in np.asarray(a, dtype=float).reshape(3))
    return (x, y, z)


def float_chain(chain: SerialChain, p_L: ArrayLike) -> FloatChain:
    """The chain's constants as floats, with the point p_L (m, in the last link)."""
    joints = []
    for j in chain.joints:
        R = j.X_PJ[:3, :3]
        joints.append(((_vec(R[0]), _vec(R[1]), _vec(R[2])), _vec(j.X_PJ[:3, 3]), _vec(j.axis_J)))
    return FloatChain(joints=tuple(joints), p_L=_vec(p_L))
