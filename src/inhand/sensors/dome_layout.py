"""Where the 41 sensing elements of the s4 optical dome sit, and their direction cosines.

s4 (Sec. III, Fig. 3) arranges 41 silicone elements "in a concentric configuration" on a
hemispherical acrylic dome but gives no ring counts or angles. We choose 1 + 8 + 16 + 16 = 41:
one element at the pole (polar angle 0) and three rings at polar angles 22.5, 45 and 67.5 deg
(equal steps along a meridian). That keeps the spacing between neighbours nearly even over
the dome: along a meridian 22.5 deg = 0.39 R; around the rings 2 pi sin(theta) R / n = 0.30 R,
0.28 R and 0.36 R.
The outer ring is turned by half a step (11.25 deg) against the middle one so that elements of
neighbouring 16-rings do not line up along one meridian. A ring at 90 deg would face sideways,
where a fingertip dome meets its mount, so the last ring stops at 67.5 deg.

Frames: S is the sensor frame (origin at the dome centre, z along the dome axis, outward). Each
element k has its own frame K_k at its position on the dome: z_K = n_k, the outward normal;
x_K = the projection of x_S onto the element's tangent plane (well defined for theta < 90 deg);
y_K = z_K x x_K. The element's normal force and its two shear components are expressed in K_k.

Direction cosines (s4 Eq. 17) of element k in S, with polar angle theta_k and azimuth phi_k::

    (alpha_k, beta_k, gamma_k) = (sin theta_k cos phi_k, sin theta_k sin phi_k, cos theta_k)

and in the workspace frame (s4 Eq. 18) ``R_WS @ (alpha_k, beta_k, gamma_k)``, where ``R_WS`` is
the sensor's orientation in the workspace. s4 writes R_WS as the finger's end rotation times a
fixed 90 deg turn about y (Eq. 16); here R_WS is whatever the robot's kinematics give for S.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError

__all__ = ["DomeLayout", "direction_cosines_W"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class DomeLayout:
    """The sensing elements of a hemispherical dome, in concentric rings.

    Attributes:
        radius_m: dome radius, m (the elements sit on the sphere of this radius about S).
        ring_counts: number of elements per ring, pole first (a pole "ring" has 1 element).
        ring_polar_deg: polar angle of each ring from z_S, deg, increasing, each < 90.
        ring_phase_deg: azimuth of each ring's first element from x_S, deg.

    Derived (read-only arrays, element order: ring by ring, azimuth increasing):
        polar_rad: (n,) polar angle theta_k, rad.
        azimuth_rad: (n,) azimuth phi_k, rad.
        n_S: (n, 3) outward unit normals = direction cosines (Eq. 17).
        p_S: (n, 3) element positions on the dome, m, in S.
        R_SK: (n, 3, 3) element frames K_k in S (columns x_K, y_K, z_K).
        ring_of: (n,) ring index of each element.
    """

    radius_m: float = 0.012
    ring_counts: tuple[int, ...] = (1, 8, 16, 16)
    ring_polar_deg: tuple[float, ...] = (0.0, 22.5, 45.0, 67.5)
    ring_phase_deg: tuple[float, ...] = (0.0, 0.0, 0.0, 11.25)
    polar_rad: FloatArray = field(init=False, repr=False, compare=False)
    azimuth_rad: FloatArray = field(init=False, repr=False, compare=False)
    n_S: FloatArray = field(init=False, repr=False, compare=False)
    p_S: FloatArray = field(init=False, repr=False, compare=False)
    R_SK: FloatArray = field(init=False, repr=False, compare=False)
    ring_of: NDArray[np.int_] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_fields(self, positive=("radius_m",))
        counts = tuple(int(c) for c in self.ring_counts)
        polar = tuple(float(a) for a in self.ring_polar_deg)
        phase = tuple(float(a) for a in self.ring_phase_deg)
        if not counts or len(polar) != len(counts) or len(phase) != len(counts):
            raise ConfigError(
                "ring_counts, ring_polar_deg and ring_phase_deg need one entry per ring, got "
                f"{self.ring_counts!r}, {self.ring_polar_deg!r}, {self.ring_phase_deg!r}"
            )
        if any(c < 1 for c in counts):
            raise ConfigError(f"ring_counts must all be >= 1, got {self.ring_counts!r}")
        if not all(0.0 <= a < 90.0 for a in polar) or any(
            b <= a for a, b in itertools.pairwise(polar)
        ):
            raise ConfigError(
                f"ring_polar_deg must increase within [0, 90) deg, got {self.ring_polar_deg!r}"
            )
        if polar[0] == 0.0 and counts[0] != 1:
            raise ConfigError(f"a ring at the pole holds 1 element, got {counts[0]}")
        th, ph, ring = [], [], []
        for i, (c, a, p0) in enumerate(zip(counts, polar, phase, strict=True)):
            for j in range(c):
                th.append(math.radians(a))
                ph.append(math.radians(p0 + 360.0 * j / c))
                ring.append(i)
        theta, phi = np.array(th), np.array(ph)
        n = np.stack(
            [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=1
        )
        x = np.array([1.0, 0.0, 0.0]) - n[:, :1] * n  # x_S projected on each tangent plane
        x /= np.linalg.norm(x, axis=1, keepdims=True)
        y = np.cross(n, x)
        R = np.stack([x, y, n], axis=2)  # columns x_K, y_K, z_K
        for name, value in (
            ("ring_counts", counts),
            ("ring_polar_deg", polar),
            ("ring_phase_deg", phase),
            ("polar_rad", theta),
            ("azimuth_rad", phi),
            ("n_S", n),
            ("p_S", self.radius_m * n),
            ("R_SK", R),
            ("ring_of", np.array(ring, dtype=int)),
        ):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def n_elements(self) -> int:
        """Number of sensing elements (41 by default)."""
        return int(self.n_S.shape[0])

    def nearest_element(self, directions_S: ArrayLike) -> NDArray[np.int_]:
        """Index of the element whose normal is closest to each direction (m, 3) in S."""
        d = np.atleast_2d(np.asarray(directions_S, dtype=float))
        d = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
        return np.asarray(np.argmax(d @ self.n_S.T, axis=1), dtype=int)

    def to_element_frames(self, f_S: ArrayLike) -> FloatArray:
        """Per-element vectors (n, 3) in S -> their components (n, 3) in each element frame K."""
        return np.asarray(np.einsum("kji,kj->ki", self.R_SK, np.asarray(f_S, dtype=float)))

    def from_element_frames(self, f_K: ArrayLike) -> FloatArray:
        """Per-element components (n, 3) in the element frames K -> vectors (n, 3) in S."""
        return np.asarray(np.einsum("kij,kj->ki", self.R_SK, np.asarray(f_K, dtype=float)))


def direction_cosines_W(layout: DomeLayout, R_WS: ArrayLike) -> FloatArray:
    """Direction cosines of every element in the workspace frame W (s4 Eq. 18), shape (n, 3).

    Args:
        layout: the dome's elements.
        R_WS: orientation of the sensor frame S in W, 3x3.
    """
    R = np.asarray(R_WS, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ConfigError(f"R_WS must be a finite 3x3 rotation, got shape {R.shape}")
    return np.asarray(layout.n_S @ R.T)
