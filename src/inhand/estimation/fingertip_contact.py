"""Contact point and normal on a spherical fingertip from a three-axis force reading.

A convex object pressing on a spherical (or hemispherical) dome of centre c and radius r pushes
into it, so the force it exerts, f, points from the contact towards the inside of the dome.
Taking the force direction as the inward normal gives (FACTS, "The s1 method in MuJoCo")::

    n = -f / |f|            (outward contact normal)
    p = c + r n = c - r f / |f|

Friction-cone bias: f is the normal force plus friction, so its direction deviates from the
true normal by the angle atan(|f_t| / f_n) <= atan(mu). The estimated point then lies up to
r * atan(mu) along the surface from the true one (e.g. 10 mm for r = 13.7 mm, mu = 1), in the
direction opposite to the friction the object exerts on the tip. Under pure squeezing (no
tangential load) the estimate is exact. A 6-axis sensor would remove the bias.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError
from inhand.sensors.readings import Force3

__all__ = ["FingertipContact", "estimate_fingertip_contact"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class FingertipContact:
    """A fingertip contact estimate, in the link frame L. Every field is finite.

    Attributes:
        valid: True when the reading was valid, finite and at least ``min_force_n``.
        force_n: magnitude of the measured force, N (0 for a non-finite reading).
        p_L: estimated contact point, m, shape (3,) (the dome centre when not valid).
        normal_L: outward unit contact normal, shape (3,) (zero when not valid).
        force_L: force the object exerts on the fingertip, N, shape (3,) (zero for a
            non-finite reading).
    """

    valid: bool
    force_n: float
    p_L: FloatArray
    normal_L: FloatArray
    force_L: FloatArray


def estimate_fingertip_contact(
    reading: Force3,
    *,
    center_L: ArrayLike,
    radius: float,
    X_LS: ArrayLike | None = None,
    min_force_n: float = 0.3,
) -> FingertipContact:
    """Contact point and outward normal from the force direction: p = c - r f/|f|, n = -f/|f|.

    Args:
        reading: the three-axis force on the fingertip, in the sensor frame S.
        center_L: centre of the spherical dome in the link frame L, m.
        radius: dome radius, m, > 0.
        X_LS: pose of the sensor frame S in L, 4x4 (identity when None).
        min_force_n: force magnitude below which there is no usable direction, N, >= 0.

    Returns:
        The estimate; ``valid=False`` (never NaN) for an invalid or non-finite reading or a
        force below ``min_force_n``.

    Raises:
        ConfigError: bad geometry arguments (not for bad readings).
    """
    c_L = np.asarray(center_L, dtype=float).reshape(-1)
    if c_L.shape != (3,) or not np.all(np.isfinite(c_L)):
        raise ConfigError(f"center_L must be a finite 3-vector, got {center_L!r}")
    if not (np.isfinite(radius) and radius > 0.0):
        raise ConfigError(f"radius must be finite and > 0 m, got {radius!r}")
    if not (np.isfinite(min_force_n) and min_force_n >= 0.0):
        raise ConfigError(f"min_force_n must be finite and >= 0 N, got {min_force_n!r}")
    X = np.eye(4) if X_LS is None else np.asarray(X_LS, dtype=float)
    if X.shape != (4, 4) or not np.all(np.isfinite(X)):
        raise ConfigError(f"X_LS must be a finite 4x4 transform, got shape {X.shape}")
    f_S = np.asarray(reading.force_S, dtype=float).reshape(-1)
    if f_S.shape != (3,) or not np.all(np.isfinite(f_S)):
        return FingertipContact(False, 0.0, c_L.copy(), np.zeros(3), np.zeros(3))
    f_L = X[:3, :3] @ f_S
    magnitude = float(np.linalg.norm(f_L))
    if not reading.valid or magnitude < max(min_force_n, 1e-12):
        return FingertipContact(False, magnitude, c_L.copy(), np.zeros(3), f_L)
    n_L = -f_L / magnitude
    return FingertipContact(True, magnitude, c_L + radius * n_L, n_L, f_L)
