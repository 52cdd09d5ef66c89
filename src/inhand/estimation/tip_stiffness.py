"""The fingertip's penetration coefficients k of s3 (Sec. II.C) identified from a press test.

s3 sets each fingertip's virtual target D_i = diag(k_x, k_y, k_z) f_ci past the contact: k (m/N)
is how far the target must go into the object per newton the finger should push, i.e. the
compliance of the servo (at that posture) in series with the contact's softness, which the
paper tunes by hand per object (egg [3, 3, 9], cups [2, 2, 5] and [3.5, 3.5, 9], no unit given).
FACTS shows the hand's and the contact's parts are of similar size and that the paper's values
did not transfer, so k is identified: press the fingertip in by known target displacements d_j,
measure the realised push f_j (e.g. the servo estimate's ``push_W``) and fit, through the
origin (no displacement, no force),

    per axis a:   k_a = sum_j d_ja f_ja / sum_j f_ja^2,
    isotropic:    k = sum_j d_j . f_j / sum_j |f_j|^2,

in whatever frame the caller expresses both (a press frame with z along the pressed normal,
the object's). An axis is identified when both its displacement and its force were loaded
(some |d_a| > ``min_displacement_m`` and some |f_a| > ``min_force_n``): a press along z leaves
x and y unidentified (NaN) even when friction puts force on them. The quality
measure is the uncentred R^2 = 1 - sum |d - diag(k) f|^2 / sum |d|^2 over the identified axes,
with the RMS residual in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError

__all__ = ["TipStiffnessFit", "fit_tip_stiffness"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, kw_only=True)
class TipStiffnessFit:
    """A fitted D = diag(k) f.

    Attributes:
        k_m_per_n: k per axis, m/N, shape (3,) (all equal when isotropic; NaN where not
            identified).
        identified: per axis, whether the press test loaded it, shape (3,).
        isotropic: one k for all axes.
        rms_residual_m: RMS over samples of |d - diag(k) f| on the identified axes, m.
        r_squared: uncentred R^2 of the fit on the identified axes (1: exact).
        n_samples: samples used.
    """

    k_m_per_n: FloatArray
    identified: BoolArray
    isotropic: bool
    rms_residual_m: float
    r_squared: float
    n_samples: int

    def displacement_m(self, force_n: ArrayLike) -> FloatArray:
        """s3's D = diag(k) f for a push f (N), m; NaN on axes not identified."""
        return np.asarray(self.k_m_per_n * _vec3(force_n, "force_n"), dtype=float)

    def force_n(self, displacement_m: ArrayLike) -> FloatArray:
        """The push diag(k)^-1 d a displacement d (m) should give, N; NaN where not
        identified."""
        return np.asarray(_vec3(displacement_m, "displacement_m") / self.k_m_per_n, dtype=float)


def fit_tip_stiffness(
    displacements_m: ArrayLike,
    forces_n: ArrayLike,
    *,
    isotropic: bool = False,
    min_force_n: float = 0.05,
    min_displacement_m: float = 1e-4,
) -> TipStiffnessFit:
    """Least-squares k of D = diag(k) f from a press test (module docstring).

    Args:
        displacements_m: target displacements past the contact, m, shape (n, 3).
        forces_n: the pushes they realised, N, shape (n, 3), same frame and sign (the force
            the fingertip applies, so that k > 0).
        isotropic: fit one k for all axes.
        min_force_n: an axis needs some |f_a| above this to be identified, N (> 0).
        min_displacement_m: and some |d_a| above this, m (> 0).

    Raises:
        ConfigError: mismatched or non-finite samples, no axis loaded, or a k <= 0 (the
            displacements and forces have opposite signs: the wrong convention).
    """
    d = np.asarray(displacements_m, dtype=float)
    f = np.asarray(forces_n, dtype=float)
    if d.ndim != 2 or d.shape[1] != 3 or f.shape != d.shape or d.shape[0] < 1:
        raise ConfigError(
            f"displacements_m and forces_n must both be (n, 3) with n >= 1, got {d.shape} and "
            f"{f.shape}"
        )
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(f))):
        raise ConfigError("displacements_m and forces_n must be finite")
    for name, v in (("min_force_n", min_force_n), ("min_displacement_m", min_displacement_m)):
        if not (math.isfinite(v) and v > 0):
            raise ConfigError(f"{name} must be finite and > 0, got {v}")
    if isotropic:
        loaded = bool(
            np.max(np.linalg.norm(f, axis=1)) > min_force_n
            and np.max(np.linalg.norm(d, axis=1)) > min_displacement_m
        )
        identified = np.full(3, loaded)
    else:
        identified = (np.max(np.abs(f), axis=0) > min_force_n) & (
            np.max(np.abs(d), axis=0) > min_displacement_m
        )
    if not np.any(identified):
        raise ConfigError(
            f"no axis was loaded above min_force_n={min_force_n} N and min_displacement_m="
            f"{min_displacement_m} m (largest |f| per axis "
            f"{np.max(np.abs(f), axis=0).round(4).tolist()} N, |d| "
            f"{np.max(np.abs(d), axis=0).round(6).tolist()} m)"
        )
    if isotropic:
        k = np.full(3, float(np.sum(d * f) / np.sum(f * f)))
    else:
        k = np.full(3, math.nan)
        ax = np.flatnonzero(identified)
        k[ax] = np.sum(d[:, ax] * f[:, ax], axis=0) / np.sum(f[:, ax] ** 2, axis=0)
    if np.any(k[identified] <= 0):
        raise ConfigError(
            f"fitted k {k.tolist()} m/N is not positive: give the force the fingertip applies "
            "(the push), in the displacements' frame"
        )
    ax = np.flatnonzero(identified)
    r = d[:, ax] - k[ax] * f[:, ax]
    ss_res, ss_tot = float(np.sum(r * r)), float(np.sum(d[:, ax] ** 2))
    return TipStiffnessFit(
        k_m_per_n=k,
        identified=identified,
        isotropic=isotropic,
        rms_residual_m=math.sqrt(ss_res / d.shape[0]),
        r_squared=1.0 - ss_res / ss_tot if ss_tot > 0 else math.nan,
        n_samples=int(d.shape[0]),
    )


def _vec3(value: ArrayLike, name: str) -> FloatArray:
    a = np.asarray(value, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be 3 finite numbers, got {value!r}")
    return a
