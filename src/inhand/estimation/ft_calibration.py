"""Gain and bias calibration of a six-axis force/torque sensor (s5, Appendix A.1, Eqs. A1-A6).

A known mass m is mounted on the sensor with its centre of mass at ``r_COM`` (in the sensor frame
S) and held static in N poses. An IMU gives the gravity vector in S, hence the expected force
``f~_i = m g_i`` and torque ``tau~_i = r_COM x f~_i`` (Sec. A.1). The sensor model is

- forces (Eq. A1): the sensor reports ``f_i = diag(c) f~_i + f0`` (gain c, bias f0);
  recalibrated forces are ``f_CAL = diag(c)^-1 (f_i - f0)`` (Eq. A3);
- torques (Eq. A4): ``tau~_i = tau0 + diag(g) tau_i``, regressed linearly in the stacked form
  of Eq. A5; recalibrated torques are ``tau_CAL = tau0 + diag(g) tau_i`` (Eq. A6).

**The force cost.** The paper regresses c and f0 from magnitudes alone (Eq. A1): the
recalibrated force must have the length of the expected one, which needs no knowledge of how
the IMU is rotated relative to S. As printed, Eq. A1 equates a sum of squares (N^2) to a norm (N)
and Eq. A2 mixes the two; we minimise the residual of Eq. A1 written consistently in force
units, ``r_i = ||diag(c)^-1 (f_i - f0)|| - ||f~_i||`` (N), with ``scipy.optimize.least_squares``
(the counterpart of MATLAB's ``lsqnonlin`` the paper used). With one calibration mass
``||f~_i||`` is the same in every pose and A2's weight ``||f_i - f0||`` is nearly constant, so
both costs have the same minimiser up to how noise is weighted. ``method="vector"`` instead
fits ``f_i = diag(c) f~_i + f0`` per axis by linear least squares, using the IMU's direction too
(then the IMU-to-S rotation must be known).

Everything here is pure numpy/scipy on arrays and readings (no simulator).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError
from inhand.sensors.readings import Wrench

__all__ = [
    "MIN_FORCE_POSES",
    "MIN_RELATIVE_SINGULAR_VALUE",
    "MIN_TORQUE_POSES",
    "FTCalibration",
    "ForceFitMethod",
    "fit_force_calibration",
    "fit_torque_calibration",
]

FloatArray = NDArray[np.float64]
ForceFitMethod = Literal["magnitude", "vector"]

MIN_FORCE_POSES = 7
"""Fewest poses for the force fit: 6 unknowns (c, f0) plus one to leave a residual."""
MIN_TORQUE_POSES = 3
"""Fewest poses for the torque fit: per axis 2 unknowns (g_k, tau0_k) plus one."""
MIN_RELATIVE_SINGULAR_VALUE = 1e-2
"""A pose set is degenerate when its column-normalised regressor has a smaller ratio of the
smallest to the largest singular value (evaluated on the noise-free expected wrenches)."""
_AXES = ("x", "y", "z")


def _pair(
    name_a: str, a: ArrayLike, name_b: str, b: ArrayLike, minimum: int
) -> tuple[FloatArray, FloatArray]:
    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    if x.ndim != 2 or x.shape[1] != 3:
        raise ConfigError(f"{name_a} must have shape (N, 3), got {x.shape}")
    if y.shape != x.shape:
        raise ConfigError(f"{name_b} must have the shape of {name_a} {x.shape}, got {y.shape}")
    for name, arr in ((name_a, x), (name_b, y)):
        if not np.all(np.isfinite(arr)):
            rows = sorted({int(i) for i in np.argwhere(~np.isfinite(arr))[:, 0]})
            raise ConfigError(f"{name} holds NaN or inf (rows {rows[:10]})")
    if x.shape[0] < minimum:
        raise ConfigError(f"the fit needs at least {minimum} poses, got {x.shape[0]}")
    return x, y


def _check_conditioning(design: FloatArray, what: str) -> None:
    norms = np.linalg.norm(design, axis=0)
    if np.any(norms == 0.0):
        raise ConfigError(f"degenerate pose set: {what} has an all-zero regressor column")
    s = np.linalg.svd(design / norms, compute_uv=False)
    ratio = float(s[-1] / s[0])
    if ratio < MIN_RELATIVE_SINGULAR_VALUE:
        raise ConfigError(
            f"degenerate pose set: {what} is not excited (relative singular value {ratio:.2g} < "
            f"{MIN_RELATIVE_SINGULAR_VALUE:g}); use orientations that point gravity along both "
            "signs of every sensor axis"
        )


def _magnitude_residual(x: FloatArray, f_raw: FloatArray, norm_expected: FloatArray) -> FloatArray:
    c, f0 = x[:3], x[3:]
    return np.asarray(np.linalg.norm((f_raw - f0) / c, axis=1) - norm_expected)


def fit_force_calibration(
    f_raw: ArrayLike, f_expected: ArrayLike, *, method: ForceFitMethod = "magnitude"
) -> tuple[FloatArray, FloatArray]:
    """Regress the force gain c and bias f0 of Eq. A1 (cost: see the module docstring).

    Args:
        f_raw: measured forces f_i, N, shape (N, 3), each the average of a static pose.
        f_expected: expected forces f~_i = m g_i, N, shape (N, 3) (method "magnitude" uses only
            their norms).
        method: "magnitude" (Eq. A1, least_squares) or "vector" (per-axis linear fit).

    Returns:
        (c (3,), f0 (3,) N): the sensor reports ``f = diag(c) f_true + f0``.

    Raises:
        ConfigError: fewer than MIN_FORCE_POSES poses, mismatched shapes, NaN, an unknown
            method, or a degenerate pose set (gravity not spread over the sensor axes).
    """
    f, fe = _pair("f_raw", f_raw, "f_expected", f_expected, MIN_FORCE_POSES)
    norm_e = np.linalg.norm(fe, axis=1)
    if method == "vector":
        c, f0 = np.empty(3), np.empty(3)
        for k in range(3):
            design = np.column_stack([fe[:, k], np.ones(len(fe))])
            _check_conditioning(design, f"force axis {_AXES[k]}")
            (c[k], f0[k]), *_ = scipy.linalg.lstsq(design, f[:, k])
        if np.any(c <= 0.0):
            raise ConfigError(f"the fitted force gains {c} are not all > 0: check the signs")
        return c, f0
    if method != "magnitude":
        raise ConfigError(f"method must be 'magnitude' or 'vector', got {method!r}")
    if np.any(norm_e <= 0.0):
        raise ConfigError("every expected force must be non-zero for the magnitude fit")
    u = fe / norm_e[:, None]
    _check_conditioning(np.hstack([u**2, u]), "the force fit (Eq. A1)")
    # Start at c = 1 with the centre of the sphere |f - f0| = |f~| (linear in f0, -|f0|^2).
    lin = np.column_stack([2.0 * f, np.ones(len(f))])
    sol, *_ = scipy.linalg.lstsq(lin, np.sum(f**2, axis=1) - norm_e**2)
    x0 = np.concatenate([np.ones(3), sol[:3]])
    scale = float(np.mean(norm_e))
    result = scipy.optimize.least_squares(
        _magnitude_residual,
        x0,
        args=(f, norm_e),
        bounds=(np.r_[np.full(3, 1e-6), np.full(3, -np.inf)], np.full(6, np.inf)),
        x_scale=np.r_[np.ones(3), np.full(3, scale)],
        ftol=1e-14,
        xtol=1e-14,
        gtol=1e-14,
    )
    if not result.success:
        raise ConfigError(f"the force fit did not converge: {result.message}")
    return result.x[:3].copy(), result.x[3:].copy()


def fit_torque_calibration(
    tau_raw: ArrayLike, tau_expected: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Regress the torque gain g and bias tau0 of Eq. A4 by linear least squares (Eq. A5).

    Stacks ``tau~_i = A_i [g; tau0]`` with ``A_i = [diag(tau_i), I_3]`` over every pose.

    Args:
        tau_raw: measured torques tau_i, N m, shape (N, 3).
        tau_expected: expected torques tau~_i = r_COM x f~_i, N m, shape (N, 3).

    Returns:
        (g (3,), tau0 (3,) N m): ``tau_true = tau0 + diag(g) tau``.

    Raises:
        ConfigError: fewer than MIN_TORQUE_POSES poses, mismatched shapes, NaN, or an axis
            whose expected torque does not vary (e.g. r_COM along that axis gives tau = 0 on it).
    """
    tau, te = _pair("tau_raw", tau_raw, "tau_expected", tau_expected, MIN_TORQUE_POSES)
    n = len(tau)
    for k in range(3):  # conditioning on the noise-free expected torques
        _check_conditioning(np.column_stack([te[:, k], np.ones(n)]), f"torque axis {_AXES[k]}")
    A = np.zeros((3 * n, 6))  # Eq. A5, rows of pose i at 3i..3i+2
    for k in range(3):
        A[k::3, k] = tau[:, k]
        A[k::3, 3 + k] = 1.0
    x, *_ = scipy.linalg.lstsq(A, te.reshape(-1))
    return x[:3].copy(), x[3:].copy()


def _vec(name: str, value: ArrayLike, *, positive: bool) -> FloatArray:
    a = np.array(value, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or (positive and np.any(a <= 0.0)):
        rule = "finite and > 0" if positive else "finite"
        raise ConfigError(f"FTCalibration.{name} must be 3 values, {rule}, got {value!r}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class FTCalibration:
    """A fitted calibration (Eqs. A3 and A6).

    Attributes:
        c: force gains (3,), > 0.
        f0: force biases (3,), N.
        g: torque gains (3,), > 0 (``tau_true = tau0 + g * tau``).
        tau0: torque biases (3,), N m.
    """

    c: FloatArray
    f0: FloatArray
    g: FloatArray
    tau0: FloatArray

    def __post_init__(self) -> None:
        for name, positive in (("c", True), ("f0", False), ("g", True), ("tau0", False)):
            object.__setattr__(self, name, _vec(name, getattr(self, name), positive=positive))

    @classmethod
    def identity(cls) -> FTCalibration:
        """Unit gains, zero biases."""
        return cls(c=np.ones(3), f0=np.zeros(3), g=np.ones(3), tau0=np.zeros(3))

    @classmethod
    def fit(
        cls,
        f_raw: ArrayLike,
        f_expected: ArrayLike,
        tau_raw: ArrayLike,
        tau_expected: ArrayLike,
        *,
        method: ForceFitMethod = "magnitude",
    ) -> FTCalibration:
        """Both regressions (:func:`fit_force_calibration`, :func:`fit_torque_calibration`)."""
        c, f0 = fit_force_calibration(f_raw, f_expected, method=method)
        g, tau0 = fit_torque_calibration(tau_raw, tau_expected)
        return cls(c=c, f0=f0, g=g, tau0=tau0)

    def calibrate_force(self, f: ArrayLike) -> FloatArray:
        """Eq. A3: diag(c)^-1 (f - f0), N, for forces of shape (..., 3)."""
        return np.asarray((np.asarray(f, dtype=float) - self.f0) / self.c)

    def calibrate_torque(self, tau: ArrayLike) -> FloatArray:
        """Eq. A6: tau0 + diag(g) tau, N m, for torques of shape (..., 3)."""
        return np.asarray(self.tau0 + self.g * np.asarray(tau, dtype=float))

    def apply(self, reading: Wrench) -> Wrench:
        """The recalibrated wrench W_CAL (Eq. A6); time, validity, frame and flags are kept."""
        return dataclasses.replace(
            reading,
            force_S=self.calibrate_force(reading.force_S),
            torque_S=self.calibrate_torque(reading.torque_S),
        )
