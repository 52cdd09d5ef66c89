"""Rotations: axis-angle, SO(3) exp/log, quaternions (wxyz), swing-twist.

Quaternions are wxyz (MuJoCo's order) everywhere in inhand; conversions to scipy use
``scalar_first=True``. All functions are pure: numpy arrays in and out, computed on the plain
floats of :mod:`inhand.spatial.float_rotations` where a small matrix is per-tick work.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError
from inhand.spatial.float_rotations import (
    Vec,
    mul_transpose_floats,
    rotation_angle_floats,
    so3_exp_floats,
    so3_log_floats,
)

__all__ = [
    "axis_angle_to_matrix",
    "matrix_to_quat",
    "mean_rotation",
    "normalize_axis",
    "orthonormal_basis",
    "quat_to_matrix",
    "rotation_angle",
    "skew",
    "so3_exp",
    "so3_log",
    "swing_twist",
]

FloatArray = NDArray[np.float64]
_EPS = 1e-12
#: 1 + trace(R) = 4 w^2 above which swing_twist reads the twist from R directly (w^2 >= 0.01)
_FAST_TWIST_MIN = 0.04


def normalize_axis(axis: ArrayLike, *, name: str = "axis") -> FloatArray:
    """Return ``axis`` as a unit 3-vector.

    Raises:
        ConfigError: if the axis is not a finite, non-zero 3-vector (the message names it).
    """
    try:
        a = np.asarray(axis, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a finite 3-vector, got {axis!r}") from None
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be a finite 3-vector, got {np.asarray(axis).tolist()!r}")
    n = float(np.linalg.norm(a))
    if n < 1e-9:
        raise ConfigError(f"{name} must be non-zero, got {a.tolist()!r}")
    return a / n


def skew(v: ArrayLike) -> FloatArray:
    """The 3x3 cross-product matrix [v]x with [v]x w = v x w."""
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def so3_exp(omega: ArrayLike) -> FloatArray:
    """Rotation matrix exp([omega]x) of a rotation vector omega (rad), by Rodrigues' formula."""
    x, y, z = np.asarray(omega, dtype=float).reshape(3).tolist()  # floats: a per-tick call
    return np.array(so3_exp_floats(x, y, z))


def so3_log(R: ArrayLike) -> FloatArray:
    """Rotation vector (rad) of a rotation matrix; the inverse of :func:`so3_exp`.

    theta / (2 sin theta) vee(R - R^T), with its series near 0; scipy's quaternion route near pi
    (:func:`~inhand.spatial.float_rotations.so3_log_floats`).
    """
    return np.array(so3_log_floats(np.asarray(R, dtype=float).tolist()))


def axis_angle_to_matrix(axis: ArrayLike, angle: float) -> FloatArray:
    """Rotation matrix R(u, angle) about the unit axis u by ``angle`` rad (right-hand rule)."""
    x, y, z = _unit_floats(axis)
    a = float(angle)
    return np.array(so3_exp_floats(x * a, y * a, z * a))


def rotation_angle(R: ArrayLike) -> float:
    """Angle (rad, in [0, pi]) of the rotation R.

    Computed as atan2(sin, cos) from the skew and trace parts of R, which stays accurate to
    machine precision near 0 (where arccos of the trace loses half the digits) and near pi.
    """
    return rotation_angle_floats(np.asarray(R, dtype=float).tolist())


def quat_to_matrix(quat_wxyz: ArrayLike) -> FloatArray:
    """Rotation matrix of a wxyz quaternion (normalised first)."""
    q = np.asarray(quat_wxyz, dtype=float)
    return np.asarray(Rotation.from_quat(q, scalar_first=True).as_matrix(), dtype=float)


def matrix_to_quat(R: ArrayLike) -> FloatArray:
    """wxyz quaternion of a rotation matrix, with w >= 0."""
    q = np.asarray(Rotation.from_matrix(np.asarray(R, dtype=float)).as_quat(scalar_first=True))
    return np.asarray(q if q[0] >= 0 else -q, dtype=float)


def orthonormal_basis(z_axis: ArrayLike) -> FloatArray:
    """A right-handed rotation matrix whose third column is the unit vector ``z_axis``.

    The first column v1 is the unit vector orthogonal to z closest to the world axis least aligned
    with z, so the basis is a deterministic, continuous-almost-everywhere function of z. This is
    the {R} frame of s1 Section II.A (any two orthogonal vectors v1, v2 serve as x and y).
    """
    z = normalize_axis(z_axis, name="z_axis")
    helper = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = helper - np.dot(helper, z) * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def swing_twist(R: ArrayLike, axis: ArrayLike) -> tuple[float, float]:
    """Decompose R = R_swing @ R_twist with R_twist a rotation about ``axis``.

    Returns:
        (twist_angle, swing_angle) in rad: the signed twist about the unit axis in (-pi, pi] and
        the unsigned swing angle (the off-axis part) in [0, pi].
    """
    ux, uy, uz = _unit_floats(axis)
    M = np.asarray(R, dtype=float)
    rows = M.tolist()  # floats: a per-tick call
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = rows
    one_plus_trace = 1.0 + (m00 + m11 + m22)  # 4 w^2 of R's quaternion
    if one_plus_trace > _FAST_TWIST_MIN:
        # q = (w, v) with w > 0: 4 w v = vee(R - R^T), so twist = 2 atan2(v.u, w) =
        # 2 atan2(vee(R - R^T).u, 4 w^2): the quaternion form's value to ~1e-14 while w^2 >= 0.01
        # (rotation angle <= 168 deg); near a half turn both parts vanish, so use the quaternion
        vee_u = (m21 - m12) * ux + (m02 - m20) * uy + (m10 - m01) * uz
        twist = 2.0 * math.atan2(vee_u, one_plus_trace)
    else:
        q = matrix_to_quat(M)
        w, v = q[0], q[1:]
        proj = float(np.dot(v, (ux, uy, uz)))
        norm = float(np.hypot(w, proj))
        if norm < _EPS:  # a 180 deg swing exactly: the twist is undefined, take zero
            return 0.0, float(np.pi)
        tw, tp = w / norm, proj / norm
        twist = 2.0 * float(np.arctan2(tp, tw))
    if twist > math.pi:
        twist -= 2.0 * math.pi
    elif twist <= -math.pi:
        twist += 2.0 * math.pi
    R_twist = so3_exp_floats(ux * twist, uy * twist, uz * twist)
    return twist, rotation_angle_floats(mul_transpose_floats(rows, R_twist))  # R_swing = R R_t^T


def _unit_floats(axis: ArrayLike) -> Vec:
    """:func:`normalize_axis` as floats, without numpy calls for a good (3,) array."""
    if isinstance(axis, np.ndarray) and axis.shape == (3,):
        x, y, z = axis.tolist()
        n = math.sqrt(x * x + y * y + z * z)
        if math.isfinite(n) and n >= 1e-9:
            return x / n, y / n, z / n
    x, y, z = normalize_axis(axis).tolist()
    return x, y, z


def mean_rotation(R: ArrayLike) -> FloatArray:
    """The chordal L2 mean of rotation matrices R (n, 3, 3): scipy's ``Rotation.mean``.

    That mean is the principal eigenvector of K = sum_i q_i q_i^T over the rotations' unit
    quaternions. Each entry of q q^T is linear in R (4 w^2 = 1 + tr R, 4 w x = R21 - R12,
    4 x y = R01 + R10, ...), so K follows from the sum of the matrices alone: one sum and one
    4x4 eigen-decomposition instead of n matrix-to-quaternion conversions (a per-tick call of
    the s2 pose filter). Equal to scipy's to rounding (tests/spatial).

    Raises:
        ConfigError: not a non-empty (n, 3, 3) array of finite numbers.
    """
    M = np.asarray(R, dtype=float)
    if M.ndim != 3 or M.shape[1:] != (3, 3) or M.shape[0] == 0 or not np.all(np.isfinite(M)):
        raise ConfigError(f"mean_rotation needs (n, 3, 3) finite matrices, got {M.shape}")
    n = float(M.shape[0])
    (s00, s01, s02), (s10, s11, s12), (s20, s21, s22) = M.sum(axis=0).tolist()
    t = s00 + s11 + s22
    K = 0.25 * np.array(
        [
            [n + t, s21 - s12, s02 - s20, s10 - s01],
            [s21 - s12, n + 2.0 * s00 - t, s01 + s10, s02 + s20],
            [s02 - s20, s01 + s10, n + 2.0 * s11 - t, s12 + s21],
            [s10 - s01, s02 + s20, s12 + s21, n + 2.0 * s22 - t],
        ]
    )
    w, x, y, z = np.linalg.eigh(K)[1][:, -1].tolist()  # wxyz, the largest eigenvalue's
    k = 1.0 / (w * w + x * x + y * y + z * z)
    return np.array(
        [
            [1.0 - 2.0 * k * (y * y + z * z), 2.0 * k * (x * y - w * z), 2.0 * k * (x * z + w * y)],
            [2.0 * k * (x * y + w * z), 1.0 - 2.0 * k * (x * x + z * z), 2.0 * k * (y * z - w * x)],
            [2.0 * k * (x * z - w * y), 2.0 * k * (y * z + w * x), 1.0 - 2.0 * k * (x * x + y * y)],
        ]
    )
