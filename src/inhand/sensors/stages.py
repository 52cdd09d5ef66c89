"""Small composable sensor stages: noise, quantisation, saturation, sampling rate and delay.

A sensor is a chain ideal signal -> :class:`GaussianNoise` -> :class:`Quantize` /
:class:`Saturate` -> :class:`SampleAndDelay` (after dm_control's ``Observable`` with its
``update_interval``, ``delay`` and ``corruptor``). The value stages are frozen and pure; the random
generator is passed in on every call, never stored. :class:`SampleAndDelay` is the one stateful
stage: it holds the samples taken but not yet delivered.
"""

from __future__ import annotations

import difflib
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Generic, NamedTuple, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError, SensorError

__all__ = [
    "CorrelatedGaussianNoise",
    "GaussianNoise",
    "Quantize",
    "Sample",
    "SampleAndDelay",
    "Saturate",
    "check_rate",
    "read_only",
    "unknown_name_error",
]

FloatArray = NDArray[np.float64]
T = TypeVar("T")


def read_only(a: ArrayLike) -> FloatArray:
    """A read-only copy of ``a``: a reading handed out again between samples cannot be
    changed by one of its consumers under the others."""
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


TIME_EPS_S = 1e-9
"""Tolerance on time comparisons, s: physics time is a sum of steps and carries rounding."""


def _nonneg_array(name: str, value: ArrayLike, *, strict: bool) -> FloatArray:
    a = np.atleast_1d(np.asarray(value, dtype=float))
    bad = ~np.isfinite(a) | ((a <= 0.0) if strict else (a < 0.0))
    if a.ndim != 1 or a.size == 0 or np.any(bad):
        rule = "> 0" if strict else ">= 0"
        raise ConfigError(f"{name} must be finite and {rule} (scalar or per axis), got {value!r}")
    return a


@dataclass(frozen=True)
class GaussianNoise:
    """Additive zero-mean Gaussian noise, independent per axis.

    Attributes:
        std: standard deviation, in the signal's unit; a scalar or one value per axis, >= 0.
    """

    std: FloatArray | float

    def __post_init__(self) -> None:
        std = _nonneg_array("GaussianNoise.std", self.std, strict=False)
        object.__setattr__(self, "std", std)
        object.__setattr__(self, "_silent", not bool(std.any()))

    def __call__(self, x: ArrayLike, rng: np.random.Generator) -> FloatArray:
        """x + n with n ~ N(0, diag(std^2)); no draw is made when every std is zero."""
        x = np.asarray(x, dtype=float)
        if x.shape[-1:] != self.std.shape and self.std.size != 1:  # type: ignore[union-attr]
            raise ConfigError(f"GaussianNoise: std of shape {np.shape(self.std)} for x {x.shape}")
        if self._silent:  # type: ignore[attr-defined]
            return x.copy()
        return x + self.std * rng.standard_normal(x.shape)

    def skip(self, shape: tuple[int, ...], rng: np.random.Generator) -> None:
        """Draw what a call on a signal of ``shape`` draws, and drop it (a sample not made)."""
        if not self._silent:  # type: ignore[attr-defined]
            rng.standard_normal(shape)


@dataclass(frozen=True)
class Quantize:
    """Round to the nearest multiple of the resolution (an ideal mid-tread quantiser).

    Attributes:
        resolution: quantisation step, in the signal's unit; a scalar or per axis, > 0.
    """

    resolution: FloatArray | float

    def __post_init__(self) -> None:
        res = _nonneg_array("Quantize.resolution", self.resolution, strict=True)
        object.__setattr__(self, "resolution", res)

    def __call__(self, x: ArrayLike) -> FloatArray:
        """resolution * round(x / resolution), elementwise."""
        res = self.resolution  # rint: np.round's half-to-even, without its Python wrapper
        return res * np.rint(np.asarray(x, dtype=float) / res)


@dataclass(frozen=True)
class Saturate:
    """Clip to the measuring range and report whether it clipped.

    Attributes:
        low: lower limit per axis (or scalar), in the signal's unit.
        high: upper limit per axis (or scalar), > low.
    """

    low: FloatArray | float
    high: FloatArray | float

    def __post_init__(self) -> None:
        low = np.atleast_1d(np.asarray(self.low, dtype=float))
        high = np.atleast_1d(np.asarray(self.high, dtype=float))
        if np.any(np.isnan(low)) or np.any(np.isnan(high)) or np.any(low >= high):
            raise ConfigError(f"Saturate needs low < high, got low={self.low!r} high={self.high!r}")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)

    def __call__(self, x: ArrayLike) -> tuple[FloatArray, bool]:
        """(clip(x, low, high), True when any element was outside the range)."""
        x = np.asarray(x, dtype=float)
        low, high = self.low, self.high
        saturated = bool((x < low).any() or (x > high).any())
        return np.clip(x, low, high), saturated


class Sample(NamedTuple, Generic[T]):
    """One sample: the time it was taken (s) and its value (a tuple: one is made per sample)."""

    t: float
    value: T


@dataclass
class SampleAndDelay(Generic[T]):
    """Sample at ``rate_hz`` on the caller's clock and deliver each sample ``delay_s`` later.

    Feed it every physics step. A sample is taken at the first call with t >= t_next, where the
    sample times t_next = t_0 + k / rate_hz are anchored at the first call's time t_0 (k counts,
    so there is no drift). When the physics step does not divide the period, each sample is
    taken at the step after its grid time (jitter < one step). The output at time t is the most
    recent sample with t_sample + delay_s <= t, or None before the first one is due. Taken but
    undelivered samples wait in a deque; older delivered ones are dropped (when a sample is
    recorded or an output asked for, so the queue stays short however rarely the output is
    read). Times only go forward. Comparisons allow ``TIME_EPS_S``.

    Attributes:
        rate_hz: sampling rate, Hz, > 0.
        delay_s: transport / processing delay, s, >= 0.
    """

    rate_hz: float
    delay_s: float = 0.0
    _t0: float | None = field(default=None, init=False, repr=False)
    _k: int = field(default=0, init=False, repr=False)
    _queue: deque[Sample[T]] = field(default_factory=deque, init=False, repr=False)
    _next_t: float = field(default=-math.inf, init=False, repr=False)

    def __post_init__(self) -> None:
        check_fields(self, positive=("rate_hz",), non_negative=("delay_s",))

    @property
    def period_s(self) -> float:
        """Sampling period 1 / rate_hz, s."""
        return 1.0 / self.rate_hz

    def reset(self) -> None:
        """Forget every sample and the time grid."""
        self._t0, self._k, self._next_t = None, 0, -math.inf
        self._queue.clear()

    @property
    def next_due_t(self) -> float:
        """When the next sample is due, s (-inf before the first): :meth:`due` is true from
        ``next_due_t - TIME_EPS_S`` on."""
        return self._next_t

    def due(self, t: float) -> bool:
        """True when a sample must be taken at time ``t`` (s)."""
        return t + TIME_EPS_S >= self._next_t  # -inf before the first sample

    def _grid_after(self, t: float) -> tuple[float, int]:
        """(t_0, k) of the grid once a sample is taken at ``t``: the next grid time is
        t_0 + k / rate_hz, the first after ``t``."""
        t0 = t if self._t0 is None else self._t0
        k, period = self._k, self.period_s
        while t0 + k * period <= t + TIME_EPS_S:
            k += 1
        return t0, k

    def next_due_after(self, t: float) -> float:
        """When the next sample is due once one is taken at ``t``, s (nothing changes)."""
        t0, k = self._grid_after(t)
        return t0 + k * self.period_s

    def superseded(self, t: float, t_read: float, dt: float) -> bool:
        """Whether a sample due at ``t`` (s) would be replaced by a later one delivered by
        ``t_read`` (s), the earliest time the output is read, when samples are taken on steps
        of ``dt`` (s): such a sample would never be output."""
        steps = max(1, math.ceil((self.next_due_after(t) - TIME_EPS_S - t) / dt))
        return t + steps * dt + self.delay_s <= t_read + TIME_EPS_S

    def skip(self, t: float) -> None:
        """Advance the grid past ``t`` as :meth:`record` does, storing nothing: the sample due
        at ``t`` is one a later sample supersedes before anybody reads the output."""
        self._t0, self._k = self._grid_after(t)
        self._next_t = self._t0 + self._k * self.period_s

    def record(self, t: float, value: T) -> None:
        """Store the sample taken at ``t`` and advance the grid past ``t``; call when ``due``."""
        self.skip(t)  # the same advance of the grid; this sample is stored
        self._queue.append(Sample(t, value))
        self._drop_delivered_before_last(t)

    def output(self, t: float) -> Sample[T] | None:
        """The most recent sample delivered by time ``t`` (s), or None if none is yet."""
        self._drop_delivered_before_last(t)
        q = self._queue
        if q and q[0].t + self.delay_s <= t + TIME_EPS_S:
            return q[0]
        return None

    def _drop_delivered_before_last(self, t: float) -> None:
        """Drop the samples a later one, delivered by ``t``, supersedes: no output from ``t``
        on can return them."""
        q = self._queue
        while len(q) >= 2 and q[1].t + self.delay_s <= t + TIME_EPS_S:
            q.popleft()

    def step(self, t: float, value: T) -> Sample[T] | None:
        """Record ``value`` if a sample is due at ``t``, then return :meth:`output` at ``t``."""
        if self.due(t):
            self.record(t, value)
        return self.output(t)


def check_rate(rate_hz: float, physics_dt_s: float, *, sensor: str) -> None:
    """Check at configuration that a sensor sampled on physics steps can reach ``rate_hz``.

    Raises:
        SensorError: when rate_hz exceeds the physics rate 1 / physics_dt_s.
    """
    physics_hz = 1.0 / physics_dt_s
    if rate_hz > physics_hz * (1.0 + 1e-9):
        raise SensorError(
            f"{sensor}: rate_hz {rate_hz:g} exceeds the physics rate {physics_hz:g} Hz "
            f"(timestep {physics_dt_s:g} s); samples are taken on physics steps"
        )


def unknown_name_error(kind: str, name: str, existing: Sequence[str]) -> SensorError:
    """A SensorError for an unknown model element, naming close matches and what exists."""
    close = difflib.get_close_matches(name, existing, n=5, cutoff=0.5)
    hint = f"; similar: {', '.join(close)}" if close else ""
    shown = ", ".join(existing[:40]) + (" ..." if len(existing) > 40 else "")
    return SensorError(f"no {kind} named {name!r} in the model{hint}; {kind}s: {shown}")


@dataclass(frozen=True)
class CorrelatedGaussianNoise:
    """Additive zero-mean Gaussian noise with a full covariance (axes correlated).

    The draw is ``x + L z`` with ``z ~ N(0, I)`` and ``L L^T = covariance``; L is the Cholesky
    factor, or for a singular (positive semi-definite) covariance ``V sqrt(diag(w))`` from its
    eigen-decomposition ``V diag(w) V^T``.

    Attributes:
        covariance: (n, n) symmetric positive semi-definite covariance, in the signal's unit
            squared (a wrench sensor: N^2, N^2 m, N^2 m^2 blocks).
    """

    covariance: FloatArray
    _factor: FloatArray = field(init=False, repr=False, compare=False)
    _is_zero: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        cov = np.array(self.covariance, dtype=float)
        if cov.ndim != 2 or cov.shape[0] != cov.shape[1] or cov.size == 0:
            raise ConfigError(
                f"CorrelatedGaussianNoise.covariance must be a square (n, n) matrix, "
                f"got shape {cov.shape}"
            )
        if not np.all(np.isfinite(cov)):
            raise ConfigError("CorrelatedGaussianNoise.covariance must be finite, got NaN/inf")
        scale = max(float(np.max(np.abs(cov))), 1e-300)
        if not np.allclose(cov, cov.T, rtol=1e-9, atol=1e-12 * scale):
            raise ConfigError("CorrelatedGaussianNoise.covariance must be symmetric")
        eigval, eigvec = np.linalg.eigh(cov)
        if eigval[0] < -1e-12 * scale:
            raise ConfigError(
                "CorrelatedGaussianNoise.covariance must be positive semi-definite, "
                f"smallest eigenvalue {eigval[0]:.3g}"
            )
        try:
            factor = np.linalg.cholesky(cov)
        except np.linalg.LinAlgError:
            factor = eigvec * np.sqrt(np.clip(eigval, 0.0, None))
        cov.setflags(write=False)
        factor.setflags(write=False)
        object.__setattr__(self, "covariance", cov)
        object.__setattr__(self, "_factor", factor)
        object.__setattr__(self, "_is_zero", not bool(np.any(factor)))

    def __call__(self, x: ArrayLike, rng: np.random.Generator) -> FloatArray:
        """x + L z, z ~ N(0, I) of shape (n,); no draw is made when the covariance is zero."""
        x = np.asarray(x, dtype=float)
        n = self._factor.shape[0]
        if x.shape != (n,):
            raise SensorError(
                f"CorrelatedGaussianNoise expects a signal of shape ({n},), got {x.shape}"
            )
        if self._is_zero:
            return x.copy()
        return np.asarray(x + self._factor @ rng.standard_normal(n), dtype=float)
