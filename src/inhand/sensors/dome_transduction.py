"""Optical transduction of the s4 dome: element forces <-> contact-image grey value, centroid.

s4 Sec. III: a force on an element's columnar feeler collapses its conical feelers onto the
acrylic dome; light scatters out where they touch, and a camera sees a bright spot per element.
The integrated grey value G of the spot gives the normal force and the displacement u of its
centroid (Eq. 1, u = u_x i + u_y j) gives the shear, through calibration curves identified as
"bi-linear" (Eq. 2)::

    F_x = f(u_x),   F_y = f(u_y),   F_z = g(G)

We model the camera side the other way round: the simulated element force goes through the
inverse curves to (G, u), picks up image noise, a dark threshold and quantisation, is clipped at
the element's range, and comes back through g and f as the reported force. So the reading carries
exactly the errors a calibrated real dome would have, no more.

Calibration figures: s4 names the bilinear form but prints no curve. Ours are illustrative,
chosen so the paper's thresholds sit inside the range and its centroid threshold dr = 0.004 mm is
a shear change of 0.08 N (the paper's force increment): g has a knee at 0.5 N (F1), with the
steeper image response below it (the conical feelers' contact area grows fastest at first) and
3 N full scale (above F2 = 1.8 N); f has a knee at 0.3 N and +-1.5 N full scale. Replace them with
a real sensor's identified curves.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError
from inhand.sensors.stages import GaussianNoise, Quantize

__all__ = ["BilinearCurve", "DomeImage", "DomeTransduction"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class BilinearCurve:
    """An odd, monotone two-segment calibration curve y = c(x) through the origin.

    ``y = (y_knee / x_knee) x`` for ``|x| <= x_knee``, then ``y_knee + slope_2 (|x| - x_knee)``
    with the sign of x.

    Attributes:
        x_knee: image quantity at the knee (grey levels x pixels for g, m for f), > 0.
        y_knee: force at the knee, N, > 0.
        slope_2: force per image unit beyond the knee, > 0.
    """

    x_knee: float
    y_knee: float
    slope_2: float

    def __post_init__(self) -> None:
        check_fields(self, positive=("x_knee", "y_knee", "slope_2"))

    @property
    def slope_1(self) -> float:
        """Force per image unit below the knee."""
        return self.y_knee / self.x_knee

    def __call__(self, x: ArrayLike) -> FloatArray:
        """Force from the image quantity (the calibration curve of s4 Eq. 2)."""
        x = np.asarray(x, dtype=float)
        a = np.abs(x)
        y = np.where(
            a <= self.x_knee, self.slope_1 * a, self.y_knee + self.slope_2 * (a - self.x_knee)
        )
        return np.asarray(np.sign(x) * y, dtype=float)

    def inverse(self, y: ArrayLike) -> FloatArray:
        """Image quantity from the force (the sensor's physical response)."""
        y = np.asarray(y, dtype=float)
        a = np.abs(y)
        x = np.where(
            a <= self.y_knee, a / self.slope_1, self.x_knee + (a - self.y_knee) / self.slope_2
        )
        return np.asarray(np.sign(y) * x, dtype=float)


def _default_g() -> BilinearCurve:
    # 12000 grey.px/N below 0.5 N, 3000 grey.px/N above: G = 13500 at 3 N.
    return BilinearCurve(x_knee=6000.0, y_knee=0.5, slope_2=1.0 / 3000.0)


def _default_f() -> BilinearCurve:
    # 0.05 mm/N below 0.3 N, 0.025 mm/N above: u = 0.045 mm at 1.5 N.
    return BilinearCurve(x_knee=15e-6, y_knee=0.3, slope_2=1.0 / 25e-6)


@dataclass(frozen=True)
class DomeImage:
    """One frame's per-element image quantities and the forces they give back.

    Attributes:
        grey_value: (n,) integrated grey value G, grey levels x pixels.
        centroid_displacement: (n, 2) centroid displacement u in the element frames, m.
        normal_force_n: (n,) g(G), N, >= 0.
        shear_force_K: (n, 2) (f(u_x), f(u_y)), N.
        saturated: (n,) True where G or u was clipped.
        slip_speed_m_s: (n,) each element's sliding speed over the object, m/s (the sensor
            fills it from the taxels; empty when the transduction alone made the image).
    """

    grey_value: FloatArray
    centroid_displacement: FloatArray
    normal_force_n: FloatArray
    shear_force_K: FloatArray
    saturated: NDArray[np.bool_]
    slip_speed_m_s: FloatArray = field(default_factory=lambda: np.zeros(0))


@dataclass(frozen=True, kw_only=True)
class DomeTransduction:
    """Calibration curves, image noise and resolution of the dome's camera side.

    Attributes:
        g: normal calibration curve, G -> F_z (N). Default: knee 0.5 N at G = 6000, 3 N full
            scale at G = 13500 (illustrative, see the module docstring).
        f: shear calibration curve, u -> F_x or F_y (N). Default: knee 0.3 N at 0.015 mm,
            1.5 N full scale at 0.045 mm (illustrative).
        normal_range_n: largest normal force an element reports, N (G is clipped at g^-1 of it).
        shear_range_n: largest |shear| per axis an element reports, N.
        grey_noise_std: image noise on G, grey levels x pixels (default 40: ~3 mN below the
            knee, ~13 mN above; our choice for a CCD behind a fibre scope).
        grey_threshold: dark threshold of the digital filtering: G below it reads 0 (no contact)
            and u is then 0 too (default 150, ~12 mN).
        grey_resolution: quantisation of G (an integer sum of 8-bit pixels: 1).
        centroid_noise_std_m: image noise on each centroid axis, m (default 0.3 um: sub-pixel
            centroiding of a spot of ~100 pixels of ~20 um on the dome; ~6 mN of shear).
        centroid_resolution_m: quantisation of the centroid, m (default 0.5 um, 1/40 pixel).
    """

    g: BilinearCurve = field(default_factory=_default_g)
    f: BilinearCurve = field(default_factory=_default_f)
    normal_range_n: float = 3.0
    shear_range_n: float = 1.5
    grey_noise_std: float = 40.0
    grey_threshold: float = 150.0
    grey_resolution: float = 1.0
    centroid_noise_std_m: float = 0.3e-6
    centroid_resolution_m: float = 0.5e-6

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=(
                "normal_range_n",
                "shear_range_n",
                "grey_resolution",
                "centroid_resolution_m",
            ),
            non_negative=("grey_noise_std", "grey_threshold", "centroid_noise_std_m"),
        )
        if self.grey_threshold >= float(self.g.inverse(self.normal_range_n)):
            raise ConfigError(
                f"grey_threshold {self.grey_threshold} must be below the full-scale grey value "
                f"{float(self.g.inverse(self.normal_range_n)):g}"
            )

    @property
    def grey_max(self) -> float:
        """G at the normal range (the clip level)."""
        return float(self.g.inverse(self.normal_range_n))

    @property
    def centroid_max_m(self) -> float:
        """|u| per axis at the shear range (the clip level), m."""
        return float(self.f.inverse(self.shear_range_n))

    def __call__(self, f_K: ArrayLike, rng: np.random.Generator) -> DomeImage:
        """Element forces in their frames (n, 3: shear x, shear y, along z_K) -> one frame.

        The compressive normal force is ``-f_K[:, 2]`` (a push along -z_K), clipped at 0.
        Draws: one standard normal per element for G, then two per element for u (two draws
        from ``rng`` per frame, none when the noise is zero).
        """
        f = np.asarray(f_K, dtype=float)
        fn = np.maximum(-f[:, 2], 0.0)
        G = GaussianNoise(self.grey_noise_std)(self.g.inverse(fn), rng)
        u = GaussianNoise(self.centroid_noise_std_m)(self.f.inverse(f[:, :2]), rng)
        G = Quantize(self.grey_resolution)(G)
        u = Quantize(self.centroid_resolution_m)(u)
        g_max, u_max = self.grey_max, self.centroid_max_m
        saturated = (g_max < G) | np.any(np.abs(u) > u_max, axis=1)
        G = np.clip(G, 0.0, g_max)
        u = np.clip(u, -u_max, u_max)
        dark = self.grey_threshold > G
        G[dark] = 0.0
        u[dark] = 0.0
        saturated &= ~dark
        return DomeImage(
            grey_value=G,
            centroid_displacement=u,
            normal_force_n=self.g(G),
            shear_force_K=self.f(u),
            saturated=saturated,
        )
