"""A six-axis wrist force/torque sensor, like the ATI Mini40 (SI-80-4) at each hand of s5.

Pipeline (paper s5, Appendix A): ideal wrench in the sensor frame S -> :class:`GainBias` (the
sensor's own gain and bias errors, the model that calibration inverts, Eqs. A1/A3 and A4/A6) ->
:class:`~inhand.sensors.stages.CorrelatedGaussianNoise` (the no-load covariance of Eqs. A7/A8)
-> :class:`~inhand.sensors.stages.Quantize` -> :class:`~inhand.sensors.stages.Saturate` ->
:class:`~inhand.sensors.stages.SampleAndDelay`.

**Sign** (verified in tests/sensors/test_wrist_ft.py with a known mass and a known applied
force): the reading is the wrench the environment exerts on the *hand side* of the sensor, i.e.
on the body that carries the site S and everything attached beyond it, expressed in S, torque
about S's origin. MuJoCo's ``force`` / ``torque`` site sensors report the opposite, the wrench
the parent exerts on that subtree (a 1 kg mass hanging from S reads +9.81 N "up" there, and
-9.81 N along gravity here). This is the sign that makes the wrench-axis contact point of s5
Eq. 4 exact (FACTS, "Rolling contact and wrist wrenches").

**What the ideal wrench contains.** With ``compensate_inertia=False`` it is what a real strain
gauge sees: the environment's wrench plus the weight and inertia of the hand-side bodies,
``-W_parent`` (from ``cfrc_int``). With ``compensate_inertia=True`` the hand's own weight and
inertia are removed exactly, leaving the environment's wrench alone: the sum of ``cfrc_ext``
(contacts, applied forces, equality constraints) over the hand-side subtree. A real robot does
this from the hand's known mass, centre of mass and its kinematics; here it is the ideal case.
Mount S on a body welded to its parent (no joint between them), as a real sensor flange is.

Frames: S is the site frame (``site_xmat``); the simulator world W is used only internally.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError, SensorError
from inhand.sensors.readings import Wrench
from inhand.sensors.sampled import SampledSensor, element_id
from inhand.sensors.stages import CorrelatedGaussianNoise, Quantize, Sample, Saturate, read_only

__all__ = [
    "DATASHEET_RESOLUTION_N",
    "DATASHEET_RESOLUTION_NM",
    "PAPER_COVARIANCE_HAND1",
    "PAPER_COVARIANCE_HAND2",
    "PAPER_HAND1",
    "PAPER_HAND2",
    "GainBias",
    "WristFTConfig",
    "WristFTSensor",
    "expand_planar_covariance",
    "paper_ft_config",
    "planar_wrench",
]

FloatArray = NDArray[np.float64]
Vec3 = tuple[float, float, float]


def _frozen(a: ArrayLike) -> FloatArray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


#: Eq. A7: no-load covariance of hand 1's (left) sensor over (fx, fy, tz); N^2, N^2 m, N^2 m^2.
PAPER_COVARIANCE_HAND1: FloatArray = _frozen(
    [
        [1.1829e-5, 1.9456e-6, 4.261e-9],
        [1.9456e-6, 3.3399e-5, 6.4659e-8],
        [4.261e-9, 6.4659e-8, 1.9294e-9],
    ]
)
#: Eq. A8: no-load covariance of hand 2's (right) sensor over (fx, fy, tz); N^2, N^2 m, N^2 m^2.
PAPER_COVARIANCE_HAND2: FloatArray = _frozen(
    [
        [0.00037124, 4.1716e-5, -1.7737e-6],
        [4.1716e-5, 0.00030033, 3.4014e-7],
        [-1.7737e-6, 3.4014e-7, 7.1323e-8],
    ]
)
#: Table A1: datasheet resolution of fx, fy (ATI Mini40 SI-80-4), N.
DATASHEET_RESOLUTION_N = 0.02
#: Table A1: datasheet resolution of tz, N m.
DATASHEET_RESOLUTION_NM = 0.0005
_COUNT_FRACTION = 16
"""The default quantiser step is the datasheet resolution / 16; see :class:`WristFTConfig`."""
_PLANAR_AXES = (0, 1, 5)  # (fx, fy, tz) inside (fx, fy, fz, tx, ty, tz)


def expand_planar_covariance(
    planar: ArrayLike, *, off_plane_var: tuple[float, float, float] | None = None
) -> FloatArray:
    """A (6, 6) wrench covariance from a planar (3, 3) block over (fx, fy, tz).

    The block goes to rows/columns (0, 1, 5) of (fx, fy, fz, tx, ty, tz). The paper (Eqs.
    A7-A8) measured only the planar channels; the others are uncorrelated with variances
    ``off_plane_var = (var_fz N^2, var_tx N^2 m^2, var_ty N^2 m^2)``, by default our assumption
    that fz is as noisy as the mean of fx and fy and tx, ty as noisy as tz.

    Raises:
        ConfigError: the block is not (3, 3), or an off-plane variance is negative / not finite.
    """
    block = np.asarray(planar, dtype=float)
    if block.shape != (3, 3):
        raise ConfigError(f"a planar covariance is (3, 3) over (fx, fy, tz), got {block.shape}")
    if off_plane_var is None:
        off = (0.5 * (block[0, 0] + block[1, 1]), block[2, 2], block[2, 2])
    else:
        off = tuple(float(v) for v in off_plane_var)  # type: ignore[assignment]
    if len(off) != 3 or not all(math.isfinite(v) and v >= 0.0 for v in off):
        raise ConfigError(f"off_plane_var must be three finite values >= 0, got {off_plane_var!r}")
    cov = np.zeros((6, 6))
    idx = np.array(_PLANAR_AXES)
    cov[np.ix_(idx, idx)] = block
    cov[2, 2], cov[3, 3], cov[4, 4] = off
    return cov


def _vec3(name: str, value: Any, *, positive: bool = False, nonneg: bool = False) -> Vec3:
    a = np.atleast_1d(np.asarray(value, dtype=float))
    if a.size == 1:
        a = np.repeat(a, 3)
    ok = a.shape == (3,) and bool(np.all(np.isfinite(a)))
    if ok and positive:
        ok = bool(np.all(a > 0.0))
    if ok and nonneg:
        ok = bool(np.all(a >= 0.0))
    if not ok:
        rule = " > 0" if positive else (" >= 0" if nonneg else "")
        raise ConfigError(
            f"{name} must be three finite values{rule} (or one scalar), got {value!r}"
        )
    return (float(a[0]), float(a[1]), float(a[2]))


@dataclass(frozen=True, kw_only=True)
class WristFTConfig:
    """One wrist force/torque sensor (defaults: an ATI Mini40 SI-80-4 with hand 1's noise).

    Attributes:
        name: sensor name, the key of its reading in an Observation (e.g. ``"hand1_ft"``).
        site: the MuJoCo site that is the sensor frame S. The sensor measures the wrench between
            the body carrying the site (the hand side) and its parent.
        covariance: noise covariance of one raw sample over (fx, fy, fz, tx, ty, tz), a (6, 6)
            array in N^2 / N^2 m / N^2 m^2; or a planar (3, 3) block over (fx, fy, tz), expanded
            by :func:`expand_planar_covariance` (its default off-plane variances). Stored as
            (6, 6) nested tuples; :attr:`covariance_matrix` gives the array. Default: Eq. A7.
        force_gain: c of Eq. A1 per axis, > 0: the sensor reports ``f = diag(c) f_true + f0``.
        force_bias_n: f0 of Eq. A1 per axis, N.
        torque_gain: g of Eq. A4 per axis, > 0: ``tau_true = tau0 + diag(g) tau``, so the sensor
            reports ``tau = diag(g)^-1 (tau_true - tau0)``.
        torque_bias_nm: tau0 of Eq. A4 per axis, N m.
        resolution_n: quantiser step of each force channel, N (scalar or per axis). Default
            Table A1's 0.02 N / 16 = 1.25 mN. Table A1's resolution cannot be the converter's
            count: the paper measured a no-load std of 3.4 mN (fx, hand 1), far below a 20 mN
            step. We read the datasheet figure as ATI's conservative resolution and model the
            DAQ count as 4 bits finer, the coarsest power-of-two fraction at which hand 1's
            smallest std (tz 4.4e-5 N m) is still above one count (1.4 counts), so the noise
            dithers the quantiser and averaging removes its error.
        resolution_nm: quantiser step of each torque channel, N m. Default 0.0005 / 16 N m.
        range_n: force range per axis, |f| <= range_n, N (SI-80-4: 80, 80, 240).
        range_nm: torque range per axis, N m (SI-80-4: 4, 4, 4). Beyond a range the reading
            clips and is flagged saturated.
        rate_hz: output rate, Hz (the paper logged 1000 Hz); at most the physics rate.
        delay_s: latency from sampling to delivery, s (default 1 ms: our estimate for the DAQ).
        compensate_inertia: remove the weight and inertia of the hand-side bodies exactly (see
            the module docstring); False reports what the raw strain gauges see.
    """

    name: str
    site: str
    covariance: ArrayLike = field(default_factory=lambda: PAPER_COVARIANCE_HAND1.copy())
    force_gain: Vec3 = (1.0, 1.0, 1.0)
    force_bias_n: Vec3 = (0.0, 0.0, 0.0)
    torque_gain: Vec3 = (1.0, 1.0, 1.0)
    torque_bias_nm: Vec3 = (0.0, 0.0, 0.0)
    resolution_n: float | Vec3 = DATASHEET_RESOLUTION_N / _COUNT_FRACTION
    resolution_nm: float | Vec3 = DATASHEET_RESOLUTION_NM / _COUNT_FRACTION
    range_n: Vec3 = (80.0, 80.0, 240.0)
    range_nm: Vec3 = (4.0, 4.0, 4.0)
    rate_hz: float = 1000.0
    delay_s: float = 0.001
    compensate_inertia: bool = False

    def __post_init__(self) -> None:
        for field_name in ("name", "site"):
            if not getattr(self, field_name):
                raise ConfigError(f"WristFTConfig.{field_name} must be a non-empty name")
        cov = np.asarray(self.covariance, dtype=float)
        if cov.shape == (3, 3):
            cov = expand_planar_covariance(cov)
        if cov.shape != (6, 6):
            raise ConfigError(
                f"WristFTConfig.covariance must be (6, 6) over (fx, fy, fz, tx, ty, tz) or a "
                f"planar (3, 3) over (fx, fy, tz), got shape {cov.shape}"
            )
        CorrelatedGaussianNoise(cov)  # validates finite, symmetric, positive semi-definite
        object.__setattr__(self, "covariance", tuple(tuple(float(v) for v in r) for r in cov))
        for name in ("force_gain", "torque_gain"):
            object.__setattr__(self, name, _vec3(name, getattr(self, name), positive=True))
        for name in ("force_bias_n", "torque_bias_nm"):
            object.__setattr__(self, name, _vec3(name, getattr(self, name)))
        for name in ("resolution_n", "resolution_nm", "range_n", "range_nm"):
            object.__setattr__(self, name, _vec3(name, getattr(self, name), positive=True))
        check_fields(self, positive=("rate_hz",), non_negative=("delay_s",))

    @property
    def covariance_matrix(self) -> FloatArray:
        """The (6, 6) noise covariance over (fx, fy, fz, tx, ty, tz) as an array."""
        return np.array(self.covariance, dtype=float)


def paper_ft_config(
    hand: int, *, name: str, site: str, noise_scale: float = 1.0, **overrides: Any
) -> WristFTConfig:
    """The sensor of hand 1 (Eq. A7) or hand 2 (Eq. A8) of s5, under the given names.

    Args:
        hand: 1 or 2.
        name: the reading's key.
        site: the sensor site S.
        noise_scale: multiplies every noise standard deviation (covariance by its square), >= 0.
        overrides: any other :class:`WristFTConfig` field (gains, biases, compensate_inertia...).

    Raises:
        ConfigError: an unknown hand or a negative / non-finite noise_scale.
    """
    covs = {1: PAPER_COVARIANCE_HAND1, 2: PAPER_COVARIANCE_HAND2}
    if hand not in covs:
        raise ConfigError(f"hand must be 1 or 2 (s5 Eqs. A7, A8), got {hand!r}")
    if not (math.isfinite(noise_scale) and noise_scale >= 0.0):
        raise ConfigError(f"noise_scale must be finite and >= 0, got {noise_scale}")
    cov = noise_scale**2 * expand_planar_covariance(covs[hand])
    return WristFTConfig(name=name, site=site, covariance=cov, **overrides)


PAPER_HAND1 = paper_ft_config(1, name="hand1_ft", site="hand1_ft")
"""Hand 1 (left) of s5 with Eq. A7's noise; rename with ``dataclasses.replace``."""
PAPER_HAND2 = paper_ft_config(2, name="hand2_ft", site="hand2_ft")
"""Hand 2 (right) of s5 with Eq. A8's noise (about five times hand 1's std)."""


@dataclass(frozen=True)
class GainBias:
    """The sensor's own gain and bias errors on a wrench [f, tau] (s5 Eqs. A1 and A4).

    ``f = diag(c) f_true + f0`` and ``tau = diag(g)^-1 (tau_true - tau0)``.

    Attributes:
        c: force gains (3,), > 0.
        f0: force biases (3,), N.
        g: torque gains (3,), > 0, in Eq. A4's sense (true = tau0 + g * reported).
        tau0: torque biases (3,), N m.
    """

    c: Vec3
    f0: Vec3
    g: Vec3
    tau0: Vec3

    def __call__(self, wrench: ArrayLike) -> FloatArray:
        """The reported wrench (6,) for a true wrench (6,)."""
        w = np.asarray(wrench, dtype=float)
        f = np.asarray(self.c) * w[:3] + np.asarray(self.f0)
        tau = (w[3:] - np.asarray(self.tau0)) / np.asarray(self.g)
        return np.concatenate([f, tau])


def planar_wrench(reading: Wrench) -> tuple[FloatArray, float]:
    """The planar wrench (f_H (2,) N, tau_H N m) = (fx, fy), tz of a reading, in S.

    For the planar robots of s5: S is the hand frame H with z normal to the plane of motion.

    Raises:
        SensorError: the reading is not valid.
    """
    if not reading.valid:
        raise SensorError(f"reading of {reading.frame!r} at t={reading.t:g} s is not valid")
    return np.asarray(reading.force_S[:2], dtype=float).copy(), float(reading.torque_S[2])


class WristFTSensor(SampledSensor[WristFTConfig, tuple[FloatArray, bool], Wrench]):
    """A wrist F/T sensor on a compiled model; stateful only through its sample queue.

    Args:
        config: the sensor's configuration.
        model: the compiled model; the site is resolved here.

    Raises:
        SensorError: unknown site (the message lists similar names), a site on the world body,
            or a rate above the physics rate.
    """

    def __init__(self, config: WristFTConfig, model: mujoco.MjModel) -> None:
        self._model = model
        self.site_id = element_id(model, "site", config.site)
        self.body_id = int(model.site_bodyid[self.site_id])
        if self.body_id == 0:
            raise SensorError(
                f"{config.name}: site {config.site!r} is on the world body; a wrist sensor's "
                "site must be on the hand-side body, whose parent carries it"
            )
        self._subtree = _subtree(model, self.body_id)
        self._root = int(model.body_rootid[self.body_id])
        super().__init__(config, model, rate_hz=config.rate_hz, delay_s=config.delay_s)
        self._gain_bias = GainBias(
            config.force_gain, config.force_bias_n, config.torque_gain, config.torque_bias_nm
        )
        self._noise = CorrelatedGaussianNoise(config.covariance_matrix)
        self._quantize = Quantize(np.concatenate([config.resolution_n, config.resolution_nm]))
        limit = np.concatenate([config.range_n, config.range_nm])
        self._saturate = Saturate(-limit, limit)

    def external_wrench_S(self, data: mujoco.MjData) -> FloatArray:
        """Ground truth: the environment's wrench on the hand side, [f N, tau N m] (6,) in S.

        Torque about S's origin; the hand's own weight and inertia excluded (for Truth).
        """
        return self._wrench_S(data, compensate=True)

    def ideal_wrench_S(self, data: mujoco.MjData) -> FloatArray:
        """The noiseless wrench the sensor would report before its errors, (6,) in S."""
        return self._wrench_S(data, compensate=self.config.compensate_inertia)

    def _invalid(self, t: float) -> Wrench:
        zeros = np.zeros(3)
        return Wrench(
            t=t, valid=False, force_S=zeros, torque_S=zeros.copy(), frame=self.config.site
        )

    def _make(self, sample: Sample[tuple[FloatArray, bool]]) -> Wrench:
        w, saturated = sample.value
        return Wrench(
            t=sample.t,
            force_S=read_only(w[:3]),
            torque_S=read_only(w[3:]),
            frame=self.config.site,
            saturated=saturated,
        )

    def _take(self, data: mujoco.MjData, rng: np.random.Generator) -> tuple[FloatArray, bool]:
        w = self._quantize(self._noise(self._gain_bias(self.ideal_wrench_S(data)), rng))
        return self._saturate(w)

    def _wrench_S(self, data: mujoco.MjData, *, compensate: bool) -> FloatArray:
        mujoco.mj_rnePostConstraint(self._model, data)  # cfrc_int, cfrc_ext (no stepping)
        if compensate:  # the environment's wrench on every hand-side body, summed
            v = np.asarray(data.cfrc_ext[self._subtree]).sum(axis=0)
        else:  # minus the wrench the parent exerts on the hand side
            v = -np.asarray(data.cfrc_int[self.body_id])
        # com-based spatial force [torque about subtree_com of the root, force], world axes
        c_W = np.asarray(data.subtree_com[self._root])
        p_WS = np.asarray(data.site_xpos[self.site_id])
        f_W = v[3:]
        tau_S_W = v[:3] - _cross(p_WS - c_W, f_W)
        R_WS = np.asarray(data.site_xmat[self.site_id]).reshape(3, 3)
        return np.concatenate([R_WS.T @ f_W, R_WS.T @ tau_S_W])


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """a x b for 3-vectors (np.cross costs ~30 us per call in this hot path)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _subtree(model: mujoco.MjModel, body_id: int) -> NDArray[np.intp]:
    """The ids of ``body_id`` and every body below it."""
    parent = np.asarray(model.body_parentid)
    inside = np.zeros(model.nbody, dtype=bool)
    inside[body_id] = True
    for b in range(body_id + 1, model.nbody):  # MuJoCo orders parents before children
        inside[b] = inside[parent[b]]
    return np.flatnonzero(inside)
