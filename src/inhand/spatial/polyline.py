"""Polylines: length, distance of a point from one, and a reference moving along one.

Pure numpy (no MuJoCo): s3's trajectory x_d(t) through waypoints (Sec. II.A) is a
:class:`PathReference`; :func:`path_error_m` is how far a point lies from the path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError

__all__ = ["PathReference", "path_error_m", "path_length_m"]

FloatArray = NDArray[np.float64]


def path_length_m(points: ArrayLike) -> float:
    """Length of the polyline ``points`` (n, d), in its units."""
    p = np.asarray(points, dtype=float)
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def path_error_m(p: ArrayLike, points: ArrayLike) -> float:
    """Distance from the point ``p`` (d,) to the polyline ``points`` (n, d), same units."""
    q = np.asarray(p, dtype=float)
    a, b = (np.asarray(points, dtype=float)[s] for s in (slice(None, -1), slice(1, None)))
    ab = b - a
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-30)
    s = np.clip(np.einsum("ij,ij->i", q - a, ab) / denom, 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + s[:, None] * ab - q, axis=1)))


@dataclass(frozen=True)
class PathReference:
    """A reference point moving along waypoints at a constant speed, resting ``dwell`` at each
    waypoint after the first (s3's waypoint moves: the hand settles at each), then at the last.

    Attributes:
        waypoints: (n, d) points (n >= 2), in the caller's frame and units.
        speed: along the path, units per second (> 0).
        dwell: rest at each waypoint reached, s (>= 0).
    """

    waypoints: FloatArray
    speed: float
    dwell: float = 0.0

    def __post_init__(self) -> None:
        w = np.asarray(self.waypoints, dtype=float)
        if w.ndim != 2 or len(w) < 2 or not np.all(np.isfinite(w)):
            raise ConfigError(f"a path needs >= 2 finite waypoints, got shape {w.shape}")
        if not (math.isfinite(self.speed) and self.speed > 0):
            raise ConfigError(f"path speed must be > 0, got {self.speed}")
        if not (math.isfinite(self.dwell) and self.dwell >= 0):
            raise ConfigError(f"dwell must be >= 0 s, got {self.dwell}")
        object.__setattr__(self, "waypoints", w)

    @property
    def arrival_s(self) -> FloatArray:
        """When the reference reaches each waypoint, s from the start, (n,)."""
        seg = np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1)
        return np.concatenate([[0.0], np.cumsum(seg / self.speed + self.dwell) - self.dwell])

    @property
    def duration_s(self) -> float:
        """Time to the last waypoint, s."""
        return float(self.arrival_s[-1])

    def at(self, t: float) -> tuple[FloatArray, FloatArray]:
        """(position, velocity) of the reference at ``t`` s from the start."""
        times, w = self.arrival_s, self.waypoints
        still = np.zeros(w.shape[1])
        if t <= 0.0:
            return w[0].copy(), still
        if t >= times[-1]:
            return w[-1].copy(), still
        k = int(np.searchsorted(times, t, side="right")) - 1
        leave = times[k] + (self.dwell if k > 0 else 0.0)
        if t < leave:
            return w[k].copy(), still
        span = times[k + 1] - leave
        if span <= 0.0:
            return w[k + 1].copy(), still
        a = (t - leave) / span
        return w[k] + a * (w[k + 1] - w[k]), (w[k + 1] - w[k]) / span
