"""The pose of a held object from a window of fiducial poses averaged relative to the grasp.

s2 smooths its 30 Hz marker poses over a window of 20 frames (Sec. IV). Averaging poses of a
moving object in the robot base frame B lags the motion by half the window (0.33 s at 20
frames). While the object is held, its motion is mostly the tips' motion, so this filter
averages the pose *relative to each tip* instead, and maps the average through the tips'
current forward kinematics:

    X_TiO^k = X_BTi(t_k)^-1 X_BC X_CO^k          (sample k, tip frames at its capture time t_k)
    X_BO(t) = mean_i  X_BTi(t) mean_k X_TiO^k     (rotations: chordal mean; positions: mean)

which has the window's noise reduction without its lag, and, with no fresh sample (vision lost),
keeps the object rigidly on the tips: the proprioceptive drift compensation s2 proposes in Sec. V.
Slip of the object over the tips shows up as a change of X_TiO within a window. ``reference``
``"base"`` gives the paper's plain average in B (and on vision loss the last average held).

The tip frames at a sample's capture time come from a short history of the tips' poses recorded
every control tick (nearest entry; ticks are 8 ms at 125 Hz, so within 4 ms).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields, check_int
from inhand.errors import ConfigError
from inhand.sensors.readings import PoseMeasurement
from inhand.spatial.rotations import mean_rotation
from inhand.spatial.transforms import from_pos_quat, invert

__all__ = ["GraspedPoseConfig", "GraspedPoseEstimate", "GraspedPoseFilter"]

FloatArray = NDArray[np.float64]
Reference = Literal["tips", "base"]


@dataclass(frozen=True, kw_only=True)
class GraspedPoseConfig:
    """The filter's window and how it deals with a stale camera.

    Attributes:
        window: samples averaged (s2 Sec. IV: 20 frames).
        reference: ``"tips"`` (average relative to the tips, module docstring) or ``"base"``
            (the paper's plain average in B).
        max_age_s: a window whose newest sample is older than this is stale (vision lost), s.
        history_s: how far back tip poses are kept, s (beyond the camera's latency + window).
        match_s: a sample is used only if a tip record lies within this of its time, s.
        on_loss: with a stale window, ``"follow-tips"`` keeps the object rigid on the tips
            (s2 Sec. V's proprioceptive compensation; with ``reference="tips"`` this is what the
            window does anyway) or ``"hold"`` freezes the last estimate in B.
    """

    window: int = 20
    reference: Reference = "tips"
    max_age_s: float = 0.25
    history_s: float = 1.5
    match_s: float = 0.05
    on_loss: Literal["follow-tips", "hold"] = "follow-tips"

    def __post_init__(self) -> None:
        check_int(self, "window", minimum=1)
        check_fields(self, positive=("max_age_s", "history_s", "match_s"))
        if self.reference not in ("tips", "base"):
            raise ConfigError(f"reference must be 'tips' or 'base', got {self.reference!r}")
        if self.on_loss not in ("follow-tips", "hold"):
            raise ConfigError(f"on_loss must be 'follow-tips' or 'hold', got {self.on_loss!r}")


@dataclass(frozen=True)
class GraspedPoseEstimate:
    """The filter's answer at one tick.

    Attributes:
        valid: False until the first sample arrived.
        X_BO: the object (tag) frame in B, 4x4.
        fresh: False when the newest sample is older than ``max_age_s`` (vision lost).
        age_s: age of the newest sample, s.
    """

    valid: bool
    X_BO: FloatArray
    fresh: bool
    age_s: float


def _mean_pose(X: Sequence[FloatArray]) -> FloatArray:
    out = np.eye(4)
    out[:3, 3] = np.mean([x[:3, 3] for x in X], axis=0)
    out[:3, :3] = mean_rotation(np.array([x[:3, :3] for x in X]))  # scipy's Rotation.mean
    return out


class GraspedPoseFilter:
    """Sliding-window object pose, averaged relative to the tips (module docstring).

    Args:
        config: window and reference.
        X_BC: the camera's reference frame C in B (its extrinsic calibration), 4x4.
    """

    def __init__(self, config: GraspedPoseConfig, X_BC: ArrayLike) -> None:
        X = np.asarray(X_BC, dtype=float)
        if X.shape != (4, 4) or not np.all(np.isfinite(X)):
            raise ConfigError(f"X_BC must be a finite 4x4 pose, got shape {X.shape}")
        self.config = config
        self._X_BC = X
        self._tips: deque[tuple[float, tuple[FloatArray, ...]]] = deque()
        self._samples: deque[tuple[float, FloatArray, tuple[FloatArray, ...]]] = deque(
            maxlen=config.window
        )
        self._mean_TO: tuple[FloatArray, ...] = ()
        self._mean_BO: FloatArray | None = None
        self._last: FloatArray | None = None

    def record_tips(self, t: float, X_BT: Sequence[FloatArray]) -> None:
        """Keep the tips' poses at time ``t`` (s), from the encoders, for later samples."""
        self._tips.append((float(t), tuple(np.array(x, dtype=float) for x in X_BT)))
        while self._tips and self._tips[0][0] < t - self.config.history_s:
            self._tips.popleft()

    def add(self, reading: PoseMeasurement) -> bool:
        """Add a camera sample (ignored if invalid, not newer, or older than the tip history).

        Returns:
            True when the sample entered the window.
        """
        if not reading.valid or not self._tips:
            return False
        if self._samples and reading.t <= self._samples[-1][0]:
            return False
        times = np.array([t for t, _ in self._tips])
        k = int(np.argmin(np.abs(times - reading.t)))
        if abs(times[k] - reading.t) > self.config.match_s:
            return False
        X_BO = self._X_BC @ from_pos_quat(reading.p_AB, reading.quat_AB)
        tips = self._tips[k][1]
        self._samples.append((float(reading.t), X_BO, tips))
        self._mean_BO = _mean_pose([s[1] for s in self._samples])
        self._mean_TO = tuple(
            _mean_pose([invert(s[2][i]) @ s[1] for s in self._samples]) for i in range(len(tips))
        )
        self._last = (  # the estimate as of this sample: what "hold" keeps once vision is lost
            self._mean_BO
            if self.config.reference == "base"
            else _mean_pose([x @ m for x, m in zip(tips, self._mean_TO, strict=True)])
        )
        return True

    def estimate(
        self, t: float, X_BT: Sequence[FloatArray], *, held: bool = True
    ) -> GraspedPoseEstimate:
        """The object pose now, from the current tip poses (the encoders at ``t``); changes no
        state.

        ``held=False`` (the object is not yet in the grasp) gives the plain average in B; call
        :meth:`reset_window` when the grasp closes, so the tips' window holds held samples only.
        """
        if self._mean_BO is None:
            return GraspedPoseEstimate(False, np.eye(4), False, float("inf"))
        age = float(t - self._samples[-1][0])
        fresh = age <= self.config.max_age_s
        if not fresh and self.config.on_loss == "hold" and self._last is not None:
            return GraspedPoseEstimate(True, self._last.copy(), fresh, age)
        if self.config.reference == "base" or not held:
            X = self._mean_BO
        else:
            X = _mean_pose([np.asarray(x) @ m for x, m in zip(X_BT, self._mean_TO, strict=True)])
        return GraspedPoseEstimate(True, X.copy(), fresh, age)

    def reset_window(self) -> None:
        """Forget the samples (e.g. when the object was not yet held during them)."""
        self._samples.clear()
        self._mean_BO, self._mean_TO, self._last = None, (), None
