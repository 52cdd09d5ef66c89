"""The target paths of s3's experiments (Sec. III.B): the letters "RAL", a square, cup waypoints.

A path is a polyline of waypoints for the tag (the manipulation frame M of s3 Fig. 2), in the
plane of the tag's own x and y axes, relative to where the tag starts; the experiment maps it
into the hand's base frame B. :class:`PathReference` moves a reference point along it at a
constant speed (the trajectory x_d(t) of Sec. II.A); :func:`path_error_m` is the distance of a
point from the path, the error the letters' shape is judged by.

The paper gives the letters' extent only by its figure; ours are 34 mm x 15 mm, drawn in one
stroke (the tag cannot lift its pen), 147 mm long.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError

__all__ = [
    "PathReference",
    "cup_path_mm",
    "path_error_m",
    "path_length_m",
    "ral_path_mm",
    "square_path_mm",
]

FloatArray = NDArray[np.float64]

_R = [(0, 0), (0, 15), (6, 15), (8.6, 13.9), (9.5, 11.25), (8.6, 8.6), (6, 7.5), (0, 7.5), (9, 0)]
_A = [(12, 0), (17, 15), (22, 0), (20.33, 5), (13.67, 5), (20.33, 5), (22, 0)]
_L = [(26, 15), (26, 0), (34, 0)]


def ral_path_mm() -> FloatArray:
    """The letters "RAL" in one stroke, (n, 2) mm in the tag's plane, starting at (0, 0).

    R: up the stem, round the bowl, back to the stem, down the leg; along the baseline to A;
    up and down A, out along its bar and back; across to the top of L, down, along its foot.
    """
    return np.array(_R + _A + _L, dtype=float)


def square_path_mm(side_mm: float = 20.0) -> FloatArray:
    """A closed square of ``side_mm`` (s3 Fig. 4's fingertip square), (5, 2) mm from (0, 0)."""
    if not (math.isfinite(side_mm) and side_mm > 0):
        raise ConfigError(f"square side must be > 0 mm, got {side_mm}")
    s = float(side_mm)
    return np.array([(0, 0), (s, 0), (s, s), (0, s), (0, 0)], dtype=float)


def cup_path_mm(n_waypoints: int, step_mm: float = 10.0) -> FloatArray:
    """s3 Fig. 5's cup moves: 2 waypoints (over and up) or 3 (and back across), (n + 1, 2) mm."""
    if n_waypoints not in (2, 3):
        raise ConfigError(f"the cup runs take 2 or 3 waypoints, got {n_waypoints}")
    s = float(step_mm)
    points = [(0.0, 0.0), (s, 0.0), (s, s), (0.0, s)]
    return np.array(points[: n_waypoints + 1], dtype=float)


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
    """A reference point moving along waypoints at a constant speed, then resting at the last.

    Attributes:
        waypoints: (n, d) points (n >= 2), in the caller's frame and units.
        speed: along the path, units per second (> 0).
    """

    waypoints: FloatArray
    speed: float

    def __post_init__(self) -> None:
        w = np.asarray(self.waypoints, dtype=float)
        if w.ndim != 2 or len(w) < 2 or not np.all(np.isfinite(w)):
            raise ConfigError(f"a path needs >= 2 finite waypoints, got shape {w.shape}")
        if not (math.isfinite(self.speed) and self.speed > 0):
            raise ConfigError(f"path speed must be > 0, got {self.speed}")
        object.__setattr__(self, "waypoints", w)

    @property
    def arrival_s(self) -> FloatArray:
        """When the reference reaches each waypoint, s from the start, (n,)."""
        seg = np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1)
        return np.concatenate([[0.0], np.cumsum(seg) / self.speed])

    @property
    def duration_s(self) -> float:
        """Time to the last waypoint, s."""
        return float(self.arrival_s[-1])

    def at(self, t: float) -> tuple[FloatArray, FloatArray]:
        """(position, velocity) of the reference at ``t`` s from the start."""
        times, w = self.arrival_s, self.waypoints
        if t <= 0.0:
            return w[0].copy(), np.zeros(w.shape[1])
        if t >= times[-1]:
            return w[-1].copy(), np.zeros(w.shape[1])
        k = int(np.searchsorted(times, t, side="right")) - 1
        span = times[k + 1] - times[k]
        if span <= 0.0:
            return w[k + 1].copy(), np.zeros(w.shape[1])
        a = (t - times[k]) / span
        direction = (w[k + 1] - w[k]) / span
        return w[k] + a * (w[k + 1] - w[k]), direction
