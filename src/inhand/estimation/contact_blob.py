"""Contact region, force and centre of gravity from a tactile image (s2 Sec. II, Eq. 1).

Binarise the image at ``threshold_n``, label its connected regions (scipy.ndimage.label), keep
the largest one R (the others are noise or spurious contacts) and compute s2 Eq. 1::

    f = sum_{ij in R} f_ij          c = f^-1 sum_{ij in R} f_ij c_ij

with c_ij the taxel coordinates on the sensor surface (pad frame P). On an image with a shear
channel (``TactileImage.shear_P``, a three-axis skin) the region's tangential force is summed
the same way, s = sum_{ij in R} s_ij (a 3-vector in P). The averaging over a
region that the foam spreads across several taxels gives a sub-taxel contact position (s2
Fig. 3). :func:`blob_point_W` maps c to 3D through the pad pose X_WP that the robot computes
from its joint encoders and forward kinematics (W: the robot's reference frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from inhand.errors import ConfigError, SensorError
from inhand.sensors.readings import TactileImage
from inhand.spatial.transforms import apply

__all__ = ["ContactBlob", "blob_point_W", "estimate_contact_blob", "taxel_coordinates_P"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, kw_only=True)
class ContactBlob:
    """The contact region R of one tactile image.

    Attributes:
        valid: False when the image was invalid or no taxel reached the threshold.
        force_n: total normal force f over R, N (Eq. 1); 0 when not valid.
        centroid_P: force-weighted centre c in the pad frame P, m: (2,) (x, y on the face) for a
            flat pad, (3,) for a curved array with per-taxel positions (the weighted mean of
            surface points, which lies slightly inside a dome). Zeros when not valid.
        n_taxels: taxels in R.
        n_regions: connected regions above the threshold (R is the largest).
        mask: R as a boolean image, shape (rows, cols).
        t: time of the image, s.
        frame: name of P.
        shear_P: total tangential (friction) force over R, N, in P, shape (3,): the sum of the
            image's per-taxel shear over R; zeros when not valid; None when the image has no
            shear channel.
    """

    valid: bool
    force_n: float
    centroid_P: FloatArray
    n_taxels: int
    n_regions: int = 0
    mask: BoolArray = field(default_factory=lambda: np.zeros((0, 0), dtype=bool))
    t: float = 0.0
    frame: str = ""
    shear_P: FloatArray | None = None


def taxel_coordinates_P(image: TactileImage) -> FloatArray:
    """Taxel coordinates c_ij in P, m: (rows, cols, 2) on a flat grid, or the image's
    per-taxel positions (rows, cols, 3) when it carries them."""
    if image.taxel_p_P is not None:
        return np.asarray(image.taxel_p_P, dtype=float)
    rows, cols = np.shape(image.force_n)
    jj, ii = np.meshgrid(np.arange(cols), np.arange(rows))
    x = (jj - (cols - 1) / 2) * image.pitch_m
    y = (ii - (rows - 1) / 2) * image.pitch_m
    return np.stack([x, y], axis=-1).astype(float)


def estimate_contact_blob(
    image: TactileImage,
    *,
    threshold_n: float,
    connectivity: Literal[4, 8] = 8,
    grow_threshold_n: float | None = None,
) -> ContactBlob:
    """The largest connected contact region and its force and centroid (s2 Eq. 1).

    Args:
        image: a tactile image.
        threshold_n: binarisation threshold per taxel, N (>= 0; taxels with f_ij > threshold
            belong to a region).
        connectivity: 4 (edge neighbours) or 8 (also diagonal neighbours, the default).
        grow_threshold_n: None (default): R is the region above ``threshold_n``. A number below
            it, N (>= 0): hysteresis thresholding, R grown to every taxel above this low
            threshold connected to it (the foam's tails of the same contact, which the
            threshold would drop: about 2 % of the force on the s1 taxel domes).

    Returns:
        The blob; ``valid=False`` when the image is invalid or nothing exceeds the threshold.
        Ties in region size go to the region with the larger force.

    Raises:
        ConfigError: a bad threshold or connectivity.
        SensorError: an image that is not a 2D grid, whose taxel positions or shear do not
            match its grid, or that is marked valid but holds non-finite values.
    """
    if not (math.isfinite(threshold_n) and threshold_n >= 0.0):
        raise ConfigError(f"threshold_n must be finite and >= 0 N, got {threshold_n}")
    if grow_threshold_n is not None and not (
        math.isfinite(grow_threshold_n) and 0.0 <= grow_threshold_n <= threshold_n
    ):
        raise ConfigError(
            f"grow_threshold_n must be None or finite in [0, threshold_n = {threshold_n}] N, "
            f"got {grow_threshold_n}"
        )
    if connectivity not in (4, 8):
        raise ConfigError(f"connectivity must be 4 or 8, got {connectivity!r}")
    f = np.asarray(image.force_n, dtype=float)
    if f.ndim != 2:
        raise SensorError(f"tactile image {image.frame!r} must be a 2D grid, got shape {f.shape}")
    coords = taxel_coordinates_P(image)
    if coords.shape[:2] != f.shape or coords.shape[-1] not in (2, 3):
        raise SensorError(
            f"tactile image {image.frame!r}: taxel positions of shape {coords.shape} do not "
            f"match its {f.shape[0]} x {f.shape[1]} grid"
        )
    _finite_if_valid(image, f, "taxel")
    shear = _checked_shear(image, f)
    dim = coords.shape[-1]
    empty = ContactBlob(
        valid=False,
        force_n=0.0,
        centroid_P=np.zeros(dim),
        n_taxels=0,
        mask=np.zeros(f.shape, dtype=bool),
        t=image.t,
        frame=image.frame,
        shear_P=None if shear is None else np.zeros(3),
    )
    if not image.valid or f.size == 0:
        return empty
    structure = ndimage.generate_binary_structure(2, 1 if connectivity == 4 else 2)
    labels, n = ndimage.label(f > threshold_n, structure=structure)
    if n == 0:
        return empty
    index = np.arange(1, n + 1)
    sizes = np.asarray(ndimage.sum_labels(np.ones_like(f), labels, index))
    forces = np.asarray(ndimage.sum_labels(f, labels, index))
    best = int(np.lexsort((forces, sizes))[-1]) + 1  # largest area, then largest force
    mask = labels == best
    if grow_threshold_n is not None:  # hysteresis: the taxels above the low threshold it touches
        grown, _ = ndimage.label(f > grow_threshold_n, structure=structure)
        mask = np.isin(grown, np.unique(grown[mask]))
    force = float(f[mask].sum())
    centroid = (f[mask] @ coords[mask]) / force
    return ContactBlob(
        valid=True,
        force_n=force,
        centroid_P=np.asarray(centroid, dtype=float),
        n_taxels=int(mask.sum()),
        n_regions=int(n),
        mask=mask,
        t=image.t,
        frame=image.frame,
        shear_P=None if shear is None else np.asarray(shear[mask].sum(axis=0), dtype=float),
    )


def _checked_shear(image: TactileImage, f: FloatArray) -> FloatArray | None:
    """The image's shear channel, (rows, cols, 3), N, checked against its grid; None without."""
    if image.shear_P is None:
        return None
    shear = np.asarray(image.shear_P, dtype=float)
    if shear.shape != (*f.shape, 3):
        raise SensorError(
            f"tactile image {image.frame!r}: shear of shape {shear.shape} does not match its "
            f"{f.shape[0]} x {f.shape[1]} grid (expected {(*f.shape, 3)})"
        )
    _finite_if_valid(image, shear, "shear")
    return shear


def _finite_if_valid(image: TactileImage, values: FloatArray, what: str) -> None:
    """SensorError when an image marked valid holds non-finite ``what`` values."""
    if image.valid and not np.all(np.isfinite(values)):
        raise SensorError(
            f"tactile image {image.frame!r} is marked valid but holds "
            f"{int(np.sum(~np.isfinite(values)))} non-finite {what} values"
        )


def blob_point_W(blob: ContactBlob, X_WP: ArrayLike) -> FloatArray:
    """The blob centroid as a 3D point in W, m: p_WC = X_WP p_PC (s2 Sec. II).

    Args:
        blob: a valid blob.
        X_WP: pose of the pad frame P in W (4x4), from encoders and forward kinematics.

    Raises:
        ConfigError: the blob is not valid (it has no contact point).
    """
    if not blob.valid:
        raise ConfigError("blob_point_W needs a valid blob (the image showed no contact)")
    c = np.asarray(blob.centroid_P, dtype=float)
    p_P = np.array([c[0], c[1], 0.0]) if c.shape == (2,) else c
    return np.asarray(apply(X_WP, p_P), dtype=float)
