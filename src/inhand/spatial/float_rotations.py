"""Rotations on plain Python floats: the per-tick forms of :mod:`inhand.spatial.rotations`.

A controller tick composes a handful of 3x3 rotations; numpy's per-call overhead (~1-5 us for
a 3x3 product, ~20 us for an SVD) is then most of the cost. These functions take and return
rows as float tuples (a matrix is three row tuples) and compute the same numbers as their
numpy counterparts (:func:`~inhand.spatial.rotations.so3_exp` and ``so3_log`` are built on
them; the rest agree to rounding, which the tests hold).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = [
    "Mat",
    "Vec",
    "matmul_floats",
    "mul_transpose_floats",
    "nearest_rotation_floats",
    "rotation_angle_floats",
    "so3_exp_floats",
    "so3_log_floats",
]

Vec = tuple[float, float, float]
Mat = tuple[Vec, Vec, Vec]
"""A 3x3 matrix as its three rows."""
MatLike = Sequence[Sequence[float]]
"""Three rows of three floats (a :data:`Mat`, or an array's ``tolist()``)."""

#: so3_log leaves its closed form for scipy's quaternion route within this of a half turn, rad
_LOG_NEAR_PI = 1e-3
#: nearest_rotation_floats takes one Newton step when the row norms and det are this close to 1
_NEWTON_MAX_DEFECT = 1e-12


def so3_exp_floats(x: float, y: float, z: float) -> Mat:
    """exp([omega]x) of the rotation vector omega = (x, y, z), rad, by Rodrigues' formula."""
    xx, yy, zz, xy, xz, yz = x * x, y * y, z * z, x * y, x * z, y * z
    theta = math.sqrt(xx + yy + zz)
    if theta < 1e-8:
        a, b = 1.0, 0.5
    else:
        a, b = math.sin(theta) / theta, (1.0 - math.cos(theta)) / (theta * theta)
    # I + a K + b K^2, K = [omega]x and K^2 = omega omega^T - |omega|^2 I
    return (
        (1.0 - b * (yy + zz), b * xy - a * z, b * xz + a * y),
        (b * xy + a * z, 1.0 - b * (xx + zz), b * yz - a * x),
        (b * xz - a * y, b * yz + a * x, 1.0 - b * (xx + yy)),
    )


def so3_log_floats(R: MatLike) -> Vec:
    """Rotation vector (rad) of a rotation matrix, the inverse of :func:`so3_exp_floats`.

    theta / (2 sin theta) vee(R - R^T), with its series near 0; scipy's quaternion route within
    1e-3 rad of a half turn, where vee(R - R^T) vanishes.
    """
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = R
    vx, vy, vz = 0.5 * (m21 - m12), 0.5 * (m02 - m20), 0.5 * (m10 - m01)
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    c = 0.5 * (m00 + m11 + m22 - 1.0)
    theta = math.atan2(s, c)
    if theta > math.pi - _LOG_NEAR_PI:
        x, y, z = Rotation.from_matrix(np.array(R, dtype=float)).as_rotvec().tolist()
        return x, y, z
    k = 1.0 + theta * theta / 6.0 if theta < 1e-6 else theta / s
    return k * vx, k * vy, k * vz


def rotation_angle_floats(R: MatLike) -> float:
    """Angle (rad, in [0, pi]) of the rotation R: atan2 of its skew and trace parts."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = R
    dx, dy, dz = m21 - m12, m02 - m20, m10 - m01
    s = 0.5 * math.sqrt(dx * dx + dy * dy + dz * dz)
    return math.atan2(s, 0.5 * (m00 + m11 + m22 - 1.0))


def matmul_floats(A: MatLike, B: MatLike) -> Mat:
    """A B for 3x3 matrices given by rows."""
    (a0, a1, a2), (a3, a4, a5), (a6, a7, a8) = A
    (b0, b1, b2), (b3, b4, b5), (b6, b7, b8) = B
    return (
        (a0 * b0 + a1 * b3 + a2 * b6, a0 * b1 + a1 * b4 + a2 * b7, a0 * b2 + a1 * b5 + a2 * b8),
        (a3 * b0 + a4 * b3 + a5 * b6, a3 * b1 + a4 * b4 + a5 * b7, a3 * b2 + a4 * b5 + a5 * b8),
        (a6 * b0 + a7 * b3 + a8 * b6, a6 * b1 + a7 * b4 + a8 * b7, a6 * b2 + a7 * b5 + a8 * b8),
    )


def mul_transpose_floats(A: MatLike, B: MatLike) -> Mat:
    """A B^T for 3x3 matrices given by rows (entry ij is row i of A dot row j of B)."""
    (a0, a1, a2), (a3, a4, a5), (a6, a7, a8) = A
    (b0, b1, b2), (b3, b4, b5), (b6, b7, b8) = B
    return (
        (a0 * b0 + a1 * b1 + a2 * b2, a0 * b3 + a1 * b4 + a2 * b5, a0 * b6 + a1 * b7 + a2 * b8),
        (a3 * b0 + a4 * b1 + a5 * b2, a3 * b3 + a4 * b4 + a5 * b5, a3 * b6 + a4 * b7 + a5 * b8),
        (a6 * b0 + a7 * b1 + a8 * b2, a6 * b3 + a7 * b4 + a8 * b5, a6 * b6 + a7 * b7 + a8 * b8),
    )


def nearest_rotation_floats(R: MatLike) -> Mat:
    """The orthogonal matrix nearest R (its polar factor U V^T), for R close to a rotation.

    One Newton step of the polar iteration, X <- (X + X^-T) / 2, with X^-T = cof(X) / det(X)
    and the cofactor rows b x c, c x a, a x b of the rows a, b, c. For X = Q (I + S) (Q its polar
    factor, S symmetric) the step leaves Q (I + O(S^2)): from a product of rotations, where S is
    a few ulp, it returns U V^T to rounding and does not let rounding accumulate over steps.
    A matrix whose row norms or determinant differ from 1 by more than 1e-12 goes to the SVD.
    """
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = R
    # cofactor rows
    px, py, pz = by * cz - bz * cy, bz * cx - bx * cz, bx * cy - by * cx  # b x c
    qx, qy, qz = cy * az - cz * ay, cz * ax - cx * az, cx * ay - cy * ax  # c x a
    rx, ry, rz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx  # a x b
    det = ax * px + ay * py + az * pz
    defect = max(
        abs(det - 1.0),
        abs(ax * ax + ay * ay + az * az - 1.0),
        abs(bx * bx + by * by + bz * bz - 1.0),
        abs(cx * cx + cy * cy + cz * cz - 1.0),
    )
    if not defect <= _NEWTON_MAX_DEFECT:  # far from a rotation (or not finite): the SVD
        U, _, Vt = np.linalg.svd(np.array(R, dtype=float))
        (a0, a1, a2), (a3, a4, a5), (a6, a7, a8) = (U @ Vt).tolist()
        return (a0, a1, a2), (a3, a4, a5), (a6, a7, a8)
    h = 0.5 / det
    return (
        (0.5 * ax + h * px, 0.5 * ay + h * py, 0.5 * az + h * pz),
        (0.5 * bx + h * qx, 0.5 * by + h * qy, 0.5 * bz + h * qz),
        (0.5 * cx + h * rx, 0.5 * cy + h * ry, 0.5 * cz + h * rz),
    )
