"""The target paths of s3's experiments (Sec. III.B): the letters "RAL", a square, cup waypoints.

A path is a polyline of waypoints for the tag (the manipulation frame M of s3 Fig. 2), in the
plane of the tag's own x and y axes, relative to where the tag starts. A
:class:`~inhand.spatial.polyline.PathReference` moves the reference along it at a constant speed
(the trajectory x_d(t) of Sec. II.A); :func:`~inhand.spatial.polyline.path_error_m`, the
distance of a point from the path, is the error the letters' shape is judged by.

The paper gives the letters' extent only by its figure; ours are 34 mm x 15 mm, drawn in one
stroke (the tag cannot lift its pen), 147 mm long.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from inhand.errors import ConfigError

__all__ = ["cup_path_mm", "ral_path_mm", "square_path_mm"]

FloatArray = NDArray[np.float64]

_R = [(0, 0), (0, 15), (6, 15), (8.6, 13.9), (9.5, 11.25), (8.6, 8.6), (6, 7.5), (0, 7.5), (9, 0)]
_A = [(12, 0), (17, 15), (22, 0), (20.33, 5), (13.67, 5), (20.33, 5), (22, 0)]
_L = [(26, 15), (26, 0), (34, 0)]


def ral_path_mm(height_mm: float = 15.0, *, centred: bool = True) -> FloatArray:
    """The letters "RAL" in one stroke, ``height_mm`` tall (34 x 15 mm at 15), (n, 2) mm in the
    tag's plane.

    R: up the stem, round the bowl, back to the stem, down the leg; along the baseline to A;
    up and down A, out along its bar and back; across to the top of L, down, along its foot.
    ``centred``: the path starts at the letters' centre (where the hand holds the tag at the
    start) with a lead-in to the foot of the R, so the hand reaches half the letters' extent
    either side of where it starts rather than all of it; otherwise it starts at the foot of
    the R.
    """
    if not (math.isfinite(height_mm) and height_mm > 0):
        raise ConfigError(f"letter height must be > 0 mm, got {height_mm}")
    letters = np.array(_R + _A + _L, dtype=float) * (height_mm / 15.0)
    if not centred:
        return letters
    centre = 0.5 * (letters.min(axis=0) + letters.max(axis=0))
    return np.vstack([centre, letters]) - centre


def square_path_mm(side_mm: float = 20.0, *, centred: bool = False) -> FloatArray:
    """A closed square of ``side_mm`` (s3 Fig. 4's fingertip square), (5, 2) mm from (0, 0);
    ``centred``: from the square's centre out to a corner, round, and back (7, 2)."""
    if not (math.isfinite(side_mm) and side_mm > 0):
        raise ConfigError(f"square side must be > 0 mm, got {side_mm}")
    s = float(side_mm)
    square = np.array([(0, 0), (s, 0), (s, s), (0, s), (0, 0)], dtype=float)
    if not centred:
        return square
    return np.vstack([(0.5 * s, 0.5 * s), square, (0.5 * s, 0.5 * s)]) - 0.5 * s


def cup_path_mm(n_waypoints: int, step_mm: float = 10.0) -> FloatArray:
    """s3 Fig. 5's cup moves: 2 waypoints (over and up) or 3 (and back across), (n + 1, 2) mm."""
    if n_waypoints not in (2, 3):
        raise ConfigError(f"the cup runs take 2 or 3 waypoints, got {n_waypoints}")
    s = float(step_mm)
    points = [(0.0, 0.0), (s, 0.0), (s, s), (0.0, s)]
    return np.array(points[: n_waypoints + 1], dtype=float)
