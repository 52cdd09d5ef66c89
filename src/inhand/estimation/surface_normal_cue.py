"""The object's rotation about an axis from how the touched surfaces' normals turned (issue 12).

A second cue beside touch odometry, and independent of it: touch odometry integrates the
fingertips' motion at the contacts and assumes they do not slide, so fingertips that slide
together over a face read as the object turning with them. A face's normal turns with the
object whether or not the fingertips slide over it. A taxel dome senses where on the dome
the contact is (the blob's centroid, not the friction-tilted force direction): the dome's
outward normal there is the surface's inward normal, in the palm frame through the encoders.

Each finger in contact at the start and now gives the angle its normal turned about the task
axis u, in the plane normal to u::

    a_i = atan2(u . (n0_perp x n_perp), n0_perp . n_perp),   w_i = |n0_perp| |n_perp|

and the cue is the weighted mean sum w_i a_i / sum w_i; a normal nearly along u says nothing
about a turn about u (its weight goes to zero). On a face this is the object's turn about u;
on a round surface the normal follows the contact point rather than the object (measured on
the seed-1 hold-out suite: within 0.1-2 deg of truth on boxes and hulls, 50-85 % of it on
spheres, cylinders and ellipsoids; 80 % on the paper's cube about x, docs/reorient.md), so the
s1 controller fuses it with odometry rather than replacing it.

Pure numpy on the callers' normals; no simulator.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError

__all__ = ["NormalCueReading", "SurfaceNormalCue"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class NormalCueReading:
    """The cue at one tick.

    Attributes:
        valid: at least ``min_weight`` of normal projections perpendicular to u (fingers in
            contact both at the start and now).
        angle_rad: the weighted mean turn about u since the start, rad (NaN when not valid).
        weight: sum of the fingers' weights w_i (0 to the number of fingers).
    """

    valid: bool
    angle_rad: float
    weight: float


class SurfaceNormalCue:
    """The turn about ``axis_W`` of the touched surfaces' normals since :meth:`start`.

    Args:
        axis_W: the rotation axis u in the palm frame (normalised here).
        min_weight: the least total weight sum w_i for a valid reading (0.5: half of one
            finger's normal perpendicular to u, start and now).
    """

    def __init__(self, axis_W: ArrayLike, *, min_weight: float = 0.5) -> None:
        u = np.asarray(axis_W, dtype=float).reshape(-1)
        norm = float(np.linalg.norm(u)) if u.shape == (3,) else 0.0
        if not (math.isfinite(norm) and norm > 0.0):
            raise ConfigError(f"axis_W must be a finite non-zero 3-vector, got {axis_W!r}")
        if not (math.isfinite(min_weight) and min_weight > 0.0):
            raise ConfigError(f"min_weight must be finite and > 0, got {min_weight!r}")
        self._u = u / norm
        self._min_weight = float(min_weight)
        self._start: dict[str, FloatArray] = {}

    @property
    def started(self) -> bool:
        """Whether a start normal is known for at least one finger."""
        return bool(self._start)

    def start(self, normals_W: Mapping[str, ArrayLike | None]) -> None:
        """The normals at the start of the rotation, per finger (None: no contact sensed)."""
        self._start = {k: p for k, n in normals_W.items() if (p := self._perp(n)) is not None}

    def read(self, normals_W: Mapping[str, ArrayLike | None]) -> NormalCueReading:
        """The turn about u of the fingers' normals ``normals_W`` since the start."""
        u = self._u
        total = weighted = 0.0
        for finger, p0 in self._start.items():
            p = self._perp(normals_W.get(finger))
            if p is None:
                continue
            w = float(np.linalg.norm(p0) * np.linalg.norm(p))
            if w <= 0.0:
                continue
            angle = math.atan2(float(u @ np.cross(p0, p)), float(p0 @ p))
            total += w
            weighted += w * angle
        if total < self._min_weight:
            return NormalCueReading(False, math.nan, total)
        return NormalCueReading(True, weighted / total, total)

    def _perp(self, n: ArrayLike | None) -> FloatArray | None:
        """The unit normal's part perpendicular to u; None for no normal or a non-finite one."""
        if n is None:
            return None
        v = np.asarray(n, dtype=float).reshape(-1)
        length = float(np.linalg.norm(v)) if v.shape == (3,) else 0.0
        if not (math.isfinite(length) and length > 0.0):
            return None
        v = v / length
        return v - float(v @ self._u) * self._u
