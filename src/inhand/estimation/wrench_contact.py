"""Contact frame on a circular hand from a planar wrist wrench (s5 Section 2.1, Eqs. 3-6).

Frame H is the hand frame: origin at the centre of the circular hand of radius r0, in the plane
of motion. The input ``(f_H, tau_H)`` is the wrench **the object exerts on the hand**, expressed
in H, with the torque taken about the hand centre (a sensor that reports the reaction, such as
MuJoCo's ``force``/``torque`` site sensors, must be negated first: FACTS, s5).

A contact at angle alpha on the rim sits at ``c = r0 n(alpha)``, with outward normal
``n = [cos a, sin a]`` and tangent ``t = [-sin a, cos a]`` (Eq. 5). Eq. 3 gives
``tau = det([c f]) = r0 (cos(a) f_y - sin(a) f_x)``. Writing ``f = |f| [cos phi, sin phi]``,
``tau = r0 |f| sin(phi - a)`` and ``atan2(-f_x, f_y) = phi - pi/2``, so the two solutions are
``a = atan2(-f_x, f_y) -/+ acos(tau / (r0 |f|))``. Along them, ``f . n = -/+ |f| sin(acos(.))``:
the **minus** branch printed in Eq. 4 is the one where the object pushes into the hand
(``f . n <= 0``), so Eq. 4 is used as printed (checked on synthetic wrenches in all four
quadrants by tests/estimation/test_wrench_contact.py). The plus branch is the other rim
intersection of the wrench axis, where the same force would pull the hand outward.

Eq. 6, "t parallel to n(theta_2)", means the object side's direction angle in H is
``atan2(t_y, t_x) = alpha + pi/2``. The paper prints ``atan2(t_x, t_y)``, which is
``pi/2 - atan2(t_y, t_x) = -alpha``: it turns the wrong way as the object rolls (a roll by
delta alpha turns the object by +delta alpha, Algorithm 1). We use ``atan2(t_y, t_x)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError, SensorError
from inhand.spatial.se2 import wrap_angle

__all__ = [
    "DEFAULT_MIN_FORCE_N",
    "DEFAULT_RATIO_TOL",
    "CircularContact",
    "contact_angle_gradient",
    "estimate_circular_contact",
    "object_orientation_from_tangent",
]

FloatArray = NDArray[np.float64]

DEFAULT_MIN_FORCE_N = 0.1
"""Default force below which no contact is reported, N (5x the Mini40's 0.02 N resolution)."""

DEFAULT_RATIO_TOL = 1e-6
"""Default tolerance on |tau| / (r0 |f|) above 1 that is put down to rounding and clipped."""


@dataclass(frozen=True)
class CircularContact:
    """A contact on a circular hand, in the hand frame H. Every field is finite.

    Attributes:
        valid: True when |f| >= min_force_n and |tau| / (r0 |f|) <= 1 + ratio_tol.
        alpha_rad: contact angle alpha* on the rim, rad, in (-pi, pi] (Eq. 4); 0 when invalid.
        p_HC: contact point c = r0 n, m, shape (2,) (Eq. 5); zeros when invalid.
        n_H: outward unit normal of the hand at the contact, shape (2,); zeros when invalid.
        t_H: unit tangent [-sin a, cos a] (counter-clockwise), shape (2,); zeros when invalid.
        force_norm_n: |f|, N (also when invalid).
        normal_force_n: -f . n, the force pressing the object into the hand, N, >= 0; 0 when
            invalid.
        tangential_force_n: f . t, the friction force along t, N; 0 when invalid.
        clipped: True when |tau| / (r0 |f|) was in (1, 1 + ratio_tol] and was clipped to 1.
    """

    valid: bool
    alpha_rad: float
    p_HC: FloatArray
    n_H: FloatArray
    t_H: FloatArray
    force_norm_n: float
    normal_force_n: float = 0.0
    tangential_force_n: float = 0.0
    clipped: bool = False


def _wrench(f_H: ArrayLike, tau_H: float) -> tuple[FloatArray, float]:
    f = np.asarray(f_H, dtype=float)
    if f.shape != (2,):
        raise ConfigError(f"f_H must be a planar force of shape (2,), N, got {f_H!r}")
    if not (np.all(np.isfinite(f)) and np.isfinite(tau_H)):
        raise SensorError(f"the wrench must be finite, got f_H={f_H!r}, tau_H={tau_H!r}")
    return f, float(tau_H)


def _check_radius(r0_m: float) -> float:
    if not (np.isfinite(r0_m) and r0_m > 0.0):
        raise ConfigError(f"r0_m must be a finite hand radius > 0 m, got {r0_m!r}")
    return float(r0_m)


def _invalid(force_norm: float) -> CircularContact:
    return CircularContact(False, 0.0, np.zeros(2), np.zeros(2), np.zeros(2), force_norm)


def estimate_circular_contact(
    f_H: ArrayLike,
    tau_H: float,
    r0_m: float,
    *,
    min_force_n: float = DEFAULT_MIN_FORCE_N,
    ratio_tol: float = DEFAULT_RATIO_TOL,
) -> CircularContact:
    """Contact angle, point and frame on a circular hand from a planar wrench (Eqs. 3-5).

    ``alpha* = -acos(tau / (r0 |f|)) + atan2(-f_x, f_y)`` (Eq. 4, the branch where the object
    pushes into the hand; see the module docstring), wrapped to (-pi, pi].

    Args:
        f_H: force the object exerts on the hand, in H, N, shape (2,).
        tau_H: torque of that force about the hand centre, N m (counter-clockwise positive).
        r0_m: hand radius, m, > 0.
        min_force_n: force norm below which there is no contact, N, >= 0.
        ratio_tol: how far |tau| / (r0 |f|) may exceed 1 and still be taken as rounding (it is
            then clipped to 1 and ``clipped`` is set), >= 0. Beyond it the wrench axis misses
            the rim (the force does not act on the hand's surface) and the contact is invalid.

    Returns:
        The contact; ``valid=False`` with zero fields (never NaN) below the force threshold or
        when the wrench axis misses the rim.

    Raises:
        ConfigError: f_H is not of shape (2,), r0_m <= 0, or a threshold is negative.
        SensorError: the wrench is not finite.
    """
    f, tau = _wrench(f_H, tau_H)
    r0 = _check_radius(r0_m)
    if not (np.isfinite(min_force_n) and min_force_n >= 0.0):
        raise ConfigError(f"min_force_n must be finite and >= 0 N, got {min_force_n!r}")
    if not (np.isfinite(ratio_tol) and ratio_tol >= 0.0):
        raise ConfigError(f"ratio_tol must be finite and >= 0, got {ratio_tol!r}")
    norm = float(np.hypot(f[0], f[1]))
    if norm < min_force_n or norm == 0.0:
        return _invalid(norm)
    k = tau / (r0 * norm)
    if abs(k) > 1.0 + ratio_tol:
        return _invalid(norm)
    clipped = abs(k) > 1.0
    k = float(np.clip(k, -1.0, 1.0))
    alpha = -np.arccos(k) + np.arctan2(-f[0], f[1])  # Eq. 4
    alpha = float(wrap_angle(alpha))
    n = np.array([np.cos(alpha), np.sin(alpha)])
    t = np.array([-n[1], n[0]])
    return CircularContact(
        True,
        alpha,
        r0 * n,
        n,
        t,
        norm,
        normal_force_n=max(0.0, float(-(f @ n))),
        tangential_force_n=float(f @ t),
        clipped=clipped,
    )


def contact_angle_gradient(f_H: ArrayLike, tau_H: float, r0_m: float) -> FloatArray:
    """d alpha* / d[f_x, f_y, tau] of Eq. 4, in rad/N, rad/N, rad/(N m), shape (3,).

    With ``k = tau / (r0 |f|)``::

        d alpha/d f = [-f_y, f_x] / |f|^2 - tau f / (r0 |f|^3 sqrt(1 - k^2))
        d alpha/d tau = 1 / (r0 |f| sqrt(1 - k^2))

    Raises:
        ConfigError: bad shapes or r0_m <= 0.
        SensorError: a non-finite wrench, a zero force, or |k| >= 1 (a purely tangential force
            or an axis missing the rim, where alpha* is not differentiable).
    """
    f, tau = _wrench(f_H, tau_H)
    r0 = _check_radius(r0_m)
    n2 = float(f @ f)
    if n2 == 0.0:
        raise SensorError("alpha* has no gradient at zero force, got f_H=[0, 0]")
    norm = np.sqrt(n2)
    k = tau / (r0 * norm)
    s = 1.0 - k * k
    if not s > 0.0:
        raise SensorError(
            f"alpha* is not differentiable where |tau| / (r0 |f|) >= 1, got {abs(k)!r} "
            f"(f_H={f.tolist()}, tau_H={tau!r})"
        )
    root = np.sqrt(s)
    d_f = np.array([-f[1], f[0]]) / n2 - tau * f / (r0 * norm**3 * root)
    return np.array([d_f[0], d_f[1], 1.0 / (r0 * norm * root)])


def object_orientation_from_tangent(t_H: ArrayLike) -> float:
    """Direction angle of the contacted object side in H, rad, in (-pi, pi] (Eq. 6).

    The side lies along the hand's tangent t at the contact (``t parallel to n(theta_2)``), so
    ``theta_2 = atan2(t_y, t_x)`` (for t from Eq. 5, ``alpha + pi/2``). The paper prints
    ``atan2(t_x, t_y)``, which mirrors the angle; see the module docstring. Add the hand's
    heading to get the angle in the world frame.

    Raises:
        ConfigError: t_H is not a finite nonzero vector of shape (2,).
    """
    t = np.asarray(t_H, dtype=float)
    if t.shape != (2,) or not np.all(np.isfinite(t)) or not np.any(t != 0.0):
        raise ConfigError(f"t_H must be a finite nonzero tangent of shape (2,), got {t_H!r}")
    return float(wrap_angle(np.arctan2(t[1], t[0])))
