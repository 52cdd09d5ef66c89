"""Contact point and normal on a spherical fingertip from a three-axis force reading or a taxel
dome's image (:func:`estimate_fingertip_contact_tactile`).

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

A taxel dome with a shear channel (a three-axis skin) measures the same total force, as the
sum of its taxels' normal and shear forces; :func:`estimate_fingertip_contact_tactile` then
offers either point: the force direction's (the same estimate as above) or the blob
centroid's (no friction-cone bias).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError
from inhand.estimation.contact_blob import estimate_contact_blob
from inhand.sensors.readings import Force3, TactileImage
from inhand.spatial.transforms import apply

__all__ = [
    "FingertipContact",
    "TactilePoint",
    "contact_from_force_L",
    "contact_from_force_floats",
    "estimate_fingertip_contact",
    "estimate_fingertip_contact_tactile",
]

FloatArray = NDArray[np.float64]

TactilePoint = Literal["force", "centroid"]
"""Where a taxel dome's contact point and normal come from when it senses shear
(:func:`estimate_fingertip_contact_tactile`): the total force's direction or the blob centroid."""


_NO_NORMAL = np.zeros(3)
_NO_NORMAL.setflags(write=False)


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
        surface_normal_L: the dome's outward normal where a taxel dome senses the contact
            (its blob's centroid), shape (3,): the contact geometry, which friction does not
            tilt. Zero where it is not sensed: no blob, or a three-axis force sensor (its
            force's direction is ``normal_L``).
    """

    valid: bool
    force_n: float
    p_L: FloatArray
    normal_L: FloatArray
    force_L: FloatArray
    surface_normal_L: FloatArray = field(default_factory=lambda: _NO_NORMAL)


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
    c_L, X = _check_geometry(center_L, radius, min_force_n, X_LS, "X_LS")
    f_S = np.asarray(reading.force_S, dtype=float).reshape(-1)
    if f_S.shape != (3,) or not np.all(np.isfinite(f_S)):
        return FingertipContact(False, 0.0, c_L.copy(), np.zeros(3), np.zeros(3))
    return contact_from_force_L(X[:3, :3] @ f_S, reading.valid, c_L, radius, min_force_n)


def contact_from_force_L(
    f_L: FloatArray, valid: bool, center_L: FloatArray, radius: float, min_force_n: float
) -> FingertipContact:
    """:func:`estimate_fingertip_contact`'s estimate from a finite force already in L, N.

    The per-tick kernel: it checks neither the geometry nor the force (callers with a
    validated hand model and a finite reading use it; everyone else the checked function).
    """
    fx, fy, fz = f_L.tolist()
    ok, magnitude, p_L, n_L = contact_from_force_floats(
        (fx, fy, fz), valid, center_L.tolist(), radius, min_force_n
    )
    if not ok:
        return FingertipContact(False, magnitude, center_L.copy(), np.zeros(3), f_L)
    return FingertipContact(True, magnitude, np.array(p_L), np.array(n_L), f_L)


def contact_from_force_floats(
    f_L: tuple[float, float, float],
    valid: bool,
    center_L: list[float],
    radius: float,
    min_force_n: float,
) -> tuple[bool, float, tuple[float, float, float], tuple[float, float, float]]:
    """:func:`contact_from_force_L` in plain floats: (valid, |f| (N), p_L (m), n_L); p_L is
    the dome centre and n_L zero when not valid."""
    fx, fy, fz = f_L
    magnitude = math.sqrt(fx * fx + fy * fy + fz * fz)
    cx, cy, cz = center_L
    if not valid or magnitude < max(min_force_n, 1e-12):
        return False, magnitude, (cx, cy, cz), (0.0, 0.0, 0.0)
    nx, ny, nz = -fx / magnitude, -fy / magnitude, -fz / magnitude
    return True, magnitude, (cx + radius * nx, cy + radius * ny, cz + radius * nz), (nx, ny, nz)


def estimate_fingertip_contact_tactile(
    image: TactileImage,
    *,
    center_L: ArrayLike,
    radius: float,
    X_LP: ArrayLike | None = None,
    threshold_n: float,
    min_force_n: float = 0.3,
    point: TactilePoint = "force",
    grow_threshold_n: float | None = None,
    ignore: ArrayLike | None = None,
) -> FingertipContact:
    """Contact point, normal and force on a spherical fingertip from a taxel dome's image.

    The contact blob (:func:`~inhand.estimation.contact_blob.estimate_contact_blob`, s2 Eq. 1)
    gives the total normal force f and the force-weighted centroid c of the taxel positions.
    c lies slightly inside the dome (a mean of surface points), so it is projected radially::

        n_c = (c_L - centre) / |c_L - centre|    (outward normal at the blob)
        f_L = -f n_c + s_L                       (force on the fingertip, pressing inward)

    with s_L the blob's summed shear (``TactileImage.shear_P``) on a three-axis skin, zero on a
    pressure-only array. With shear, f_L is the total force on the tip (normal plus friction)
    as a three-axis force sensor measures it, and the reported magnitude |f_L| includes the
    friction as that sensor's does. The point and normal then come from ``point``:

    - ``"force"`` (default): the force direction, p = centre - r f_L/|f_L|, n = -f_L/|f_L|, as
      :func:`estimate_fingertip_contact` makes them from a three-axis reading (the same
      numbers for the same force): friction tilts them by atan(|s| / f) towards the friction
      cone's rim, the estimate the s1 controller's push axis, force balance and frames were
      tuned with.
    - ``"centroid"``: p = centre + r n_c, n = n_c: the blob's own point, without the
      friction-cone bias. For a footprint symmetric about the true contact, with each taxel
      reporting the load over its own area, the projected centroid is the true point up to
      the sampling error (well under the taxel spacing); a footprint cut by the array's rim
      pulls it towards the pole.

    Without a shear channel both give the centroid's point and normal and f_L = -f n_c (a
    pressure array senses no friction: its force is the normal force only).

    Args:
        image: the taxel dome's image, with per-taxel positions ``taxel_p_P`` in its frame P.
        center_L: centre of the spherical dome in the link frame L, m.
        radius: dome radius, m, > 0.
        X_LP: pose of the array frame P in L, 4x4 (identity when None).
        threshold_n: per-taxel threshold of the blob, N, >= 0 (taxels above it form regions).
        min_force_n: contact force below which there is no usable contact, N, >= 0 (|f_L|).
        point: where the contact point and normal come from with shear (above).
        grow_threshold_n: None, or the blob's low threshold, N: the region is grown to the
            connected taxels above it (hysteresis; see ``estimate_contact_blob``).
        ignore: None, or a boolean mask of the image's grid: taxels whose load is not the
            object's (a contact with the hand itself, :func:`~inhand.control.fingertips.
            hand_contact_taxels`); their force and shear are left out before the blob.

    Returns:
        The estimate; ``valid=False`` (never NaN) for an invalid image, non-finite values, no
        blob, a force below ``min_force_n`` or a centroid at the dome centre.

    Raises:
        ConfigError: bad geometry, thresholds or ``point``, an image without per-taxel
            positions (a flat pad is not a fingertip dome), or an ``ignore`` mask of another
            shape than the grid.
    """
    c_L, X = _check_geometry(center_L, radius, min_force_n, X_LP, "X_LP")
    if point not in ("force", "centroid"):
        raise ConfigError(f"point must be 'force' or 'centroid', got {point!r}")
    if image.taxel_p_P is None:
        raise ConfigError(
            f"image of {image.frame!r} has no per-taxel positions (a flat pad); "
            "estimate_fingertip_contact_tactile needs a dome image with taxel_p_P"
        )
    none = FingertipContact(False, 0.0, c_L.copy(), np.zeros(3), np.zeros(3))
    if not image.valid or not np.all(np.isfinite(image.force_n)):
        return none
    if image.shear_P is not None and not np.all(np.isfinite(image.shear_P)):
        return none
    if ignore is not None:
        image = _without(image, ignore)
    blob = estimate_contact_blob(image, threshold_n=threshold_n, grow_threshold_n=grow_threshold_n)
    if not blob.valid:
        return none
    radial = apply(X, blob.centroid_P) - c_L
    length = float(np.linalg.norm(radial))
    if length < 1e-9 * radius:  # no direction: a symmetric image about the centre
        return FingertipContact(False, float(blob.force_n), c_L.copy(), np.zeros(3), np.zeros(3))
    n_L = radial / length
    f_L = -float(blob.force_n) * n_L
    if blob.shear_P is not None:
        f_L = f_L + X[:3, :3] @ blob.shear_P
        if point == "force":
            by_force = contact_from_force_L(f_L, True, c_L, radius, min_force_n)
            return dataclasses.replace(by_force, surface_normal_L=n_L)

    force = float(np.linalg.norm(f_L))
    if force < max(min_force_n, 1e-12):
        return FingertipContact(False, force, c_L.copy(), np.zeros(3), f_L, n_L)
    return FingertipContact(True, force, c_L + radius * n_L, n_L, f_L, n_L)


def _without(image: TactileImage, ignore: ArrayLike) -> TactileImage:
    """The image with the taxels of the mask ``ignore`` unloaded (force and shear zero)."""
    mask = np.asarray(ignore)
    if mask.shape != np.shape(image.force_n) or mask.dtype != np.bool_:
        raise ConfigError(
            f"ignore must be a boolean mask of the image's {np.shape(image.force_n)} grid, "
            f"got {mask.dtype} of shape {mask.shape}"
        )
    if not mask.any():
        return image
    force = np.where(mask, 0.0, image.force_n)
    shear = None if image.shear_P is None else np.where(mask[..., None], 0.0, image.shear_P)
    return dataclasses.replace(image, force_n=force, shear_P=shear)


def _check_geometry(
    center_L: ArrayLike, radius: float, min_force_n: float, X: ArrayLike | None, name: str
) -> tuple[FloatArray, FloatArray]:
    c_L = np.asarray(center_L, dtype=float).reshape(-1)
    if c_L.shape != (3,) or not np.all(np.isfinite(c_L)):
        raise ConfigError(f"center_L must be a finite 3-vector, got {center_L!r}")
    if not (np.isfinite(radius) and radius > 0.0):
        raise ConfigError(f"radius must be finite and > 0 m, got {radius!r}")
    if not (np.isfinite(min_force_n) and min_force_n >= 0.0):
        raise ConfigError(f"min_force_n must be finite and >= 0 N, got {min_force_n!r}")
    T = np.eye(4) if X is None else np.asarray(X, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ConfigError(f"{name} must be a finite 4x4 transform, got shape {T.shape}")
    return c_L, T
