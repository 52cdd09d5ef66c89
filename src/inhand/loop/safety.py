"""The safety layer between every controller and every plant.

NaN/inf guard (hold the last good command and report a fault), joint-limit clamp, per-tick rate
limit, and a watchdog on stale observations (safe hold). It returns a verdict, it never raises.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Command, Observation
from inhand.errors import ConfigError

__all__ = ["SafetyConfig", "SafetyFilter", "SafetyVerdict"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class SafetyConfig:
    """Limits enforced on every command.

    Attributes:
        q_lower: lower joint limits, rad, shape (n,).
        q_upper: upper joint limits, rad, shape (n,).
        max_step_rad: largest change of any joint target in one control tick, rad.
        stale_after_s: an observation whose encoder sample is older than this is stale, s.
    """

    q_lower: FloatArray
    q_upper: FloatArray
    max_step_rad: float = 0.05
    stale_after_s: float = 0.05

    def __post_init__(self) -> None:
        lo, hi = np.asarray(self.q_lower, float), np.asarray(self.q_upper, float)
        if lo.shape != hi.shape or lo.ndim != 1:
            raise ConfigError(f"q_lower {lo.shape} and q_upper {hi.shape} must be equal 1-D shapes")
        if not np.all(lo < hi):
            raise ConfigError(f"every q_lower must be below q_upper; got {lo} / {hi}")
        if not self.max_step_rad > 0:
            raise ConfigError(f"max_step_rad must be > 0, got {self.max_step_rad}")
        if not self.stale_after_s > 0:
            raise ConfigError(f"stale_after_s must be > 0, got {self.stale_after_s}")


@dataclass(frozen=True)
class SafetyVerdict:
    """What the safety layer did to a command.

    Attributes:
        command: the command to send.
        fault: a reason when the controller's command was replaced by a hold; "" otherwise.
        clamped: True when a joint limit or the rate limit changed the command.
    """

    command: Command
    fault: str = ""
    clamped: bool = False


_min, _max = np.minimum, np.maximum


class SafetyFilter:
    """Filters commands tick by tick; holds only the last good command as state."""

    def __init__(self, config: SafetyConfig, q_initial: FloatArray) -> None:
        self.config = config
        q0 = np.asarray(q_initial, dtype=float)
        if q0.shape != np.shape(config.q_lower) or not np.all(np.isfinite(q0)):
            raise ConfigError(f"initial command must be a finite ({len(config.q_lower)},) vector")
        self._last = np.clip(q0, config.q_lower, config.q_upper)

    def _hold(self, fault: str) -> SafetyVerdict:
        """The verdict that holds the last command, with the fault that made it."""
        return SafetyVerdict(Command(q_target=self._last.copy()), fault=fault)

    @property
    def last_command(self) -> FloatArray:
        """The last command let through, rad."""
        return self._last.copy()

    def filter(self, command: Command, observation: Observation) -> SafetyVerdict:
        """Check one command against the observation it was computed from."""
        cfg = self.config
        q = np.asarray(command.q_target, dtype=float)
        if q.shape != self._last.shape:
            return self._hold(f"command of shape {q.shape}, expected {self._last.shape}")
        if not np.isfinite(q).all():
            return self._hold("non-finite joint target")
        age = observation.t - observation.joints.t
        if not observation.joints.valid or age > cfg.stale_after_s:
            return self._hold(f"stale joint reading ({age * 1e3:.1f} ms old)")
        # np.clip's arithmetic on finite values, as ufuncs (this runs every tick)
        q_clamped = _min(_max(q, cfg.q_lower), cfg.q_upper)
        step = cfg.max_step_rad
        q_safe = self._last + _min(_max(q_clamped - self._last, -step), step)
        clamped = bool((np.abs(q_safe - q) > 1e-12).any())
        self._last = q_safe
        return SafetyVerdict(Command(q_target=q_safe.copy()), clamped=clamped)
