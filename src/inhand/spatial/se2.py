"""Planar rigid transforms SE(2) as 3x3 homogeneous arrays, and angle wrapping.

A planar pose is written either as its parameters ``[x, y, theta]`` (position in m, heading in
rad) or as the homogeneous matrix of s5 Eq. 7::

    X_AB = [[R(theta), p_AB],      R(theta) = [[cos theta, -sin theta],
            [0,  0,    1   ]]                  [sin theta,  cos theta]]

so that ``X_AB @ X_BC = X_AC`` and ``X_AB @ [p_B, 1] = [p_A, 1]`` (Drake monograms, see
docs/conventions.md). Angles returned by this module are wrapped to (-pi, pi].
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError

__all__ = ["rot2", "se2", "se2_from_params", "se2_inv", "se2_params", "wrap_angle"]

FloatArray = NDArray[np.float64]

_TWO_PI = 2.0 * np.pi


def wrap_angle(a: ArrayLike) -> FloatArray:
    """Angle(s) a, rad, wrapped to (-pi, pi] (pi stays pi, -pi becomes pi).

    Works elementwise on a scalar or an array; a scalar input gives a 0-d array, which behaves
    as a float (use ``float(wrap_angle(a))`` for a Python float). Angles already in the interval
    come back unchanged.
    """
    if isinstance(a, float):  # the hot path of the trackers: a Python float
        if -math.pi < a <= math.pi:
            return np.asarray(a)
        w_s = math.pi - (math.pi - a) % _TWO_PI  # Python's % is numpy's mod, bit for bit
        return np.asarray(math.pi if w_s <= -math.pi else w_s)
    x = np.asarray(a, dtype=float)
    w = np.pi - np.mod(np.pi - x, _TWO_PI)
    # np.mod may round up to exactly 2 pi for a tiny negative argument: that is +pi.
    w = np.where(w <= -np.pi, np.pi, w)
    # values already in range come back unchanged (no rounding of tiny angles)
    return np.asarray(np.where((x > -np.pi) & (x <= np.pi), x, w), dtype=float)


def rot2(theta: float) -> FloatArray:
    """The 2x2 rotation R(theta) of s5 Eq. 7, theta in rad."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def se2(x: float, y: float, theta: float) -> FloatArray:
    """The 3x3 homogeneous transform of position (x, y) m and heading theta rad (s5 Eq. 7)."""
    T = np.eye(3)
    T[:2, :2] = rot2(theta)
    T[:2, 2] = (x, y)
    return T


def se2_from_params(params: ArrayLike, *, name: str = "pose") -> FloatArray:
    """The 3x3 transform of a finite pose vector ``[x, y, theta]`` (m, m, rad).

    Raises:
        ConfigError: ``params`` is not a finite 3-vector (the message uses ``name``).
    """
    v = np.asarray(params, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ConfigError(
            f"{name} must be a finite [x, y, theta] vector of shape (3,), got {params!r}"
        )
    return se2(float(v[0]), float(v[1]), float(v[2]))


def _check_se2(T: ArrayLike, name: str) -> FloatArray:
    M = np.asarray(T, dtype=float)
    if M.shape != (3, 3) or not np.all(np.isfinite(M)):
        raise ConfigError(f"{name} must be a finite 3x3 SE(2) matrix, got {T!r}")
    (a, b, _), (c, d, _), (e, f, g) = M.tolist()
    # R^T R = I to 1e-9 (+ 1e-5 relative on the diagonal, as np.allclose), det R > 0
    ok_rotation = (
        abs(a * a + c * c - 1.0) <= 1e-9 + 1e-5
        and abs(b * b + d * d - 1.0) <= 1e-9 + 1e-5
        and abs(a * b + c * d) <= 1e-9
        and a * d - b * c > 0.0
    )
    ok_row = abs(e) <= 1e-12 and abs(f) <= 1e-12 and abs(g - 1.0) <= 1e-12 + 1e-5
    if not (ok_rotation and ok_row):
        raise ConfigError(
            f"{name} must be [[R, p], [0, 0, 1]] with R a proper 2x2 rotation, got {M.tolist()}"
        )
    return M


def se2_params(T: ArrayLike) -> FloatArray:
    """The parameters ``[x, y, theta]`` (m, m, rad, theta in (-pi, pi]) of a 3x3 SE(2) matrix.

    Raises:
        ConfigError: T is not a finite 3x3 matrix [[R, p], [0, 0, 1]] with R a rotation.
    """
    M = _check_se2(T, "T")
    theta = float(wrap_angle(np.arctan2(M[1, 0], M[0, 0])))
    return np.array([M[0, 2], M[1, 2], theta])


def se2_inv(T: ArrayLike) -> FloatArray:
    """X_BA = X_AB^-1 = [[R^T, -R^T p], [0, 1]] for a 3x3 SE(2) matrix X_AB.

    Raises:
        ConfigError: T is not a finite 3x3 SE(2) matrix.
    """
    M = _check_se2(T, "T")
    R, p = M[:2, :2], M[:2, 2]
    out = np.eye(3)
    out[:2, :2] = R.T
    out[:2, 2] = -R.T @ p
    return out
