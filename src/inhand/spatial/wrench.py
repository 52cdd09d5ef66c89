"""The wrench axis: where along a line a measured force can act (s5 Section 2, Eqs. 1-2).

A force f applied at a point d (measured from a load cell's origin) gives the torque about that
origin (s5 Eq. 1, 3D; Eq. 2, planar)::

    tau = d x f                       (3D)
    tau = det([d f]) = d_x f_y - d_y f_x   (2D)

Given a measured (f, tau), every point d on the *wrench axis* reproduces tau: the line through
``d0 = f x tau / |f|^2`` (its point closest to the origin) along ``f / |f|``. In 3D a general
wrench also has a torque along f (a pitch ``h = f . tau / |f|^2``, m); no point then satisfies
Eq. 1 exactly and the line above is the wrench's screw axis, the least-squares solution of
``d x f = tau``. A pure contact force (no contact moment, as s5 assumes) has zero pitch. With no
force there is no axis: the result is flagged ``valid=False`` (never NaN).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError

__all__ = ["WrenchAxis", "moment_2d", "moment_3d", "wrench_axis", "wrench_axis_2d"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class WrenchAxis:
    """The wrench axis as a line, in the frame the wrench was expressed in.

    Attributes:
        valid: False when |f| was below the force threshold (no axis exists).
        point: point of the line closest to the origin, m, shape (3,) or (2,) (zeros when not
            valid).
        direction: unit direction of the line, along f, shape (3,) or (2,) (zeros when not
            valid).
        pitch_m: torque along f divided by |f|^2, m (0 in 2D and when not valid); nonzero means
            no point reproduces the torque exactly.
        force_norm_n: |f|, N.
    """

    valid: bool
    point: FloatArray
    direction: FloatArray
    pitch_m: float
    force_norm_n: float


def _vector(v: ArrayLike, n: int, name: str) -> FloatArray:
    a = np.asarray(v, dtype=float)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be a finite vector of shape ({n},), got {v!r}")
    return a


def _check_threshold(min_force_n: float) -> None:
    if not (np.isfinite(min_force_n) and min_force_n >= 0.0):
        raise ConfigError(f"min_force_n must be finite and >= 0 N, got {min_force_n!r}")


def moment_3d(d: ArrayLike, f: ArrayLike) -> FloatArray:
    """tau = d x f (s5 Eq. 1): torque, N m, of force f (N) applied at d (m), shape (3,)."""
    return np.asarray(np.cross(_vector(d, 3, "d"), _vector(f, 3, "f")), dtype=float)


def moment_2d(d: ArrayLike, f: ArrayLike) -> float:
    """tau = det([d f]) = d_x f_y - d_y f_x (s5 Eq. 2), N m, for planar d (m) and f (N)."""
    dv, fv = _vector(d, 2, "d"), _vector(f, 2, "f")
    return float(dv[0] * fv[1] - dv[1] * fv[0])


def wrench_axis(f: ArrayLike, tau: ArrayLike, *, min_force_n: float = 1e-9) -> WrenchAxis:
    """The 3D wrench axis of (f, tau): the points d with d x f = tau (s5 Eq. 1).

    Args:
        f: force, N, shape (3,).
        tau: torque about the frame's origin, N m, shape (3,), same frame as f.
        min_force_n: force norm below which the axis is undefined, N, >= 0.

    Returns:
        The line ``d0 + s f/|f|`` with ``d0 = f x tau / |f|^2`` and its pitch
        ``f . tau / |f|^2``; ``valid=False`` with zero fields when |f| < min_force_n (or 0).

    Raises:
        ConfigError: f or tau is not a finite 3-vector, or min_force_n < 0.
    """
    fv, tv = _vector(f, 3, "f"), _vector(tau, 3, "tau")
    _check_threshold(min_force_n)
    norm = float(np.linalg.norm(fv))
    if norm < min_force_n or norm == 0.0:
        return WrenchAxis(False, np.zeros(3), np.zeros(3), 0.0, norm)
    n2 = norm * norm
    return WrenchAxis(True, np.cross(fv, tv) / n2, fv / norm, float(fv @ tv) / n2, norm)


def wrench_axis_2d(f: ArrayLike, tau: float, *, min_force_n: float = 1e-9) -> WrenchAxis:
    """The planar wrench axis of (f, tau): the points d with det([d f]) = tau (s5 Eq. 2).

    Args:
        f: force, N, shape (2,).
        tau: torque about the frame's origin, N m (positive counter-clockwise).
        min_force_n: force norm below which the axis is undefined, N, >= 0.

    Returns:
        The line ``d0 + s f/|f|`` with ``d0 = tau [f_y, -f_x] / |f|^2``; ``valid=False`` with
        zero fields when |f| < min_force_n (or 0). ``pitch_m`` is 0.

    Raises:
        ConfigError: f is not a finite 2-vector, tau is not finite, or min_force_n < 0.
    """
    fv = _vector(f, 2, "f")
    if not np.isfinite(tau):
        raise ConfigError(f"tau must be a finite torque in N m, got {tau!r}")
    _check_threshold(min_force_n)
    norm = float(np.linalg.norm(fv))
    if norm < min_force_n or norm == 0.0:
        return WrenchAxis(False, np.zeros(2), np.zeros(2), 0.0, norm)
    d0 = float(tau) * np.array([fv[1], -fv[0]]) / (norm * norm)
    return WrenchAxis(True, d0, fv / norm, 0.0, norm)
