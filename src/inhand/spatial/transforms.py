"""Homogeneous transforms in SE(3) and SE(2) as 4x4 / 3x3 numpy arrays.

Names follow Drake's monogram notation: ``X_WF`` is the pose of frame F in frame W, ``p_WC`` a
point C measured from W's origin and expressed in W.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.spatial.rotations import axis_angle_to_matrix, quat_to_matrix

__all__ = [
    "apply",
    "from_pos_quat",
    "invert",
    "make",
    "rotation_about_line",
    "rotz",
    "se2",
]

FloatArray = NDArray[np.float64]


def make(R: ArrayLike | None = None, p: ArrayLike | None = None) -> FloatArray:
    """The 4x4 transform [[R, p], [0, 1]] (identity parts where omitted)."""
    X = np.eye(4)
    if R is not None:
        X[:3, :3] = np.asarray(R, dtype=float)
    if p is not None:
        X[:3, 3] = np.asarray(p, dtype=float)
    return X


def from_pos_quat(p: ArrayLike, quat_wxyz: ArrayLike) -> FloatArray:
    """The 4x4 transform of a position and a wxyz quaternion."""
    return make(quat_to_matrix(quat_wxyz), p)


def invert(X_AB: ArrayLike) -> FloatArray:
    """X_BA = X_AB^-1, using the rotation's transpose."""
    X = np.asarray(X_AB, dtype=float)
    R, p = X[:3, :3], X[:3, 3]
    return make(R.T, -R.T @ p)


def apply(X_AB: ArrayLike, p_B: ArrayLike) -> FloatArray:
    """p_A = X_AB p_B for one point (3,) or many points (n, 3)."""
    X = np.asarray(X_AB, dtype=float)
    pts = np.asarray(p_B, dtype=float)
    return np.asarray(pts @ X[:3, :3].T + X[:3, 3], dtype=float)


def rotz(theta: float) -> FloatArray:
    """T(z, theta): the 4x4 rotation by theta rad about the z axis (s1, Section II.C)."""
    c, s = np.cos(theta), np.sin(theta)
    return make(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]))


def rotation_about_line(u: ArrayLike, c: ArrayLike, theta: float) -> FloatArray:
    """The 4x4 rigid motion rotating by theta rad about the line through point c along axis u.

    Equals X_WR T(z_R, theta) X_WR^-1 for any frame R with origin c and z along u (s1 Sec. II.C).
    """
    R = axis_angle_to_matrix(u, theta)
    c = np.asarray(c, dtype=float)
    return make(R, c - R @ c)


def se2(x: float, y: float, theta: float) -> FloatArray:
    """The 3x3 planar transform of a position (x, y) m and heading theta rad."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])
