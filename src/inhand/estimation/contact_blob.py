"""Contact region, force and centre of gravity from a tactile image (s2 Sec. II, Eq. 1).

Binarise the image at ``threshold_n``, label its connected regions (scipy.ndimage.label), keep
the largest one R (the others are noise or spurious contacts) and compute s2 Eq. 1::

    f = sum_{ij in R} f_ij          c = f^-1 sum_{ij in R} f_ij c_ij

with c_ij the taxel coordinates on the sensor surface (pad frame P). The averaging over a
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
    """

    valid: bool
    force_n: float
    centroid_P: FloatArray
    n_taxels: int
    n_regions: int = 0
    mask: BoolArray = field(default_factory=lambda: np.zeros((0, 0), dtype=bool))
    t: float = 0.0
    frame: str = ""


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
    image: TactileImage, *, threshold_n: float, connectivity: Literal[4, 8] = 8
) -> ContactBlob:
    """The largest connected contact region and its force and centroid (s2 Eq. 1).

    Args:
        image: a tactile image.
        threshold_n: binarisation threshold per taxel, N (>= 0; taxels with f_ij > threshold
            belong to a region).
        connectivity: 4 (edge neighbours) or 8 (also diagonal neighbours, the default).

    Returns:
        The blob; ``valid=False`` when the image is invalid or nothing exceeds the threshold.
        Ties in region size go to the region with the larger force.

    Raises:
        ConfigError: a bad threshold or connectivity.
        SensorError: an image that is not a 2D grid, whose taxel positions do not match its
            grid, or that is marked valid but holds non-finite values.
    """
    if not (math.isfinite(threshold_n) and threshold_n >= 0.0):
        raise ConfigError(f"threshold_n must be finite and >= 0 N, got {threshold_n}")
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
    if image.valid and not np.all(np.isfinite(f)):
        raise SensorError(
            f"tactile image {image.frame!r} is marked valid but holds "
            f"{int(np.sum(~np.isfinite(f)))} non-finite taxel values"
        )
    dim = coords.shape[-1]
    empty = ContactBlob(
        valid=False,
        force_n=0.0,
        centroid_P=np.zeros(dim),
        n_taxels=0,
        mask=np.zeros(f.shape, dtype=bool),
        t=image.t,
        frame=image.frame,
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
