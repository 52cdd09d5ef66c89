"""Sliding-window averaging filter of pose measurements (s2 Sec. II, Table I; Sec. IV).

s2 smooths its 30 Hz fiducial pose with "a sliding-window averaging filter (across 10 samples)"
(Sec. II; 20 frames in the experiments of Sec. IV). The position is the arithmetic mean of the
window; the orientation is the chordal L2 mean of the window's rotations (scipy's
``Rotation.mean``, the rotation closest to the mean of the rotation matrices), so averaging
never leaves SO(3) or depends on a quaternion's sign.

Only valid readings enter the window, and each sample enters once: the filter is fed every
control tick with the sensor's latest reading, which repeats until the next frame arrives, so a
reading whose time ``t`` is not newer than the window's newest is skipped. For white noise of
std sigma a full window of N samples has std sigma / sqrt(N); it lags the newest sample by
(N - 1) / 2 periods, which is why the filtered reading's ``t`` is the mean sample time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError, SensorError
from inhand.sensors.readings import PoseMeasurement

__all__ = ["PoseFilterState", "filtered_pose", "initial_pose_filter", "update_pose_filter"]


@dataclass(frozen=True, kw_only=True)
class PoseFilterState:
    """The window of a sliding-window pose filter.

    Attributes:
        window: most samples averaged (s2: 10 in Sec. II, 20 in Sec. IV).
        samples: the valid readings in the window, oldest first (at most ``window``).
    """

    window: int
    samples: tuple[PoseMeasurement, ...] = ()

    def __post_init__(self) -> None:
        if isinstance(self.window, bool) or not isinstance(self.window, int) or self.window < 1:
            raise ConfigError(f"window must be an integer >= 1 sample, got {self.window!r}")
        if len(self.samples) > self.window:
            raise ConfigError(f"{len(self.samples)} samples exceed the window of {self.window}")
        if any(not s.valid for s in self.samples):
            raise ConfigError("a pose filter window holds valid readings only")


def initial_pose_filter(window: int) -> PoseFilterState:
    """An empty filter of ``window`` samples."""
    return PoseFilterState(window=window)


def update_pose_filter(state: PoseFilterState, reading: PoseMeasurement) -> PoseFilterState:
    """The state after ``reading``: appended if valid and newer than the window, oldest dropped.

    A reading of another frame pair than the window's (``frame`` / ``reference``) restarts the
    window with it.

    Raises:
        SensorError: a reading marked valid whose position is not a finite 3-vector or whose
            quaternion is not a finite unit 4-vector (wxyz).
    """
    if not reading.valid:
        return state
    p = np.asarray(reading.p_AB, dtype=float)
    q = np.asarray(reading.quat_AB, dtype=float)
    if (
        p.shape != (3,)
        or q.shape != (4,)
        or not (np.all(np.isfinite(p)) and np.all(np.isfinite(q)))
    ):
        raise SensorError(
            f"pose reading of {reading.frame!r} at t={reading.t} is marked valid but has position "
            f"{p.tolist()} and quaternion {q.tolist()} (need a finite 3-vector and 4-vector)"
        )
    if abs(float(np.linalg.norm(q)) - 1.0) > 1e-6:
        raise SensorError(
            f"pose reading of {reading.frame!r} at t={reading.t}: quaternion {q.tolist()} is not "
            "unit length"
        )
    samples = state.samples
    if samples:
        last = samples[-1]
        if (reading.frame, reading.reference) != (last.frame, last.reference):
            return PoseFilterState(window=state.window, samples=(reading,))
        if reading.t <= last.t:
            return state
    kept = samples[-(state.window - 1) :] if state.window > 1 else ()
    return PoseFilterState(window=state.window, samples=(*kept, reading))


def filtered_pose(
    state: PoseFilterState, *, t_now: float | None = None, max_age_s: float | None = None
) -> PoseMeasurement:
    """The window's mean pose; ``valid=False`` when the window is empty or stale.

    Position: mean of ``p_AB``. Orientation: ``Rotation.mean`` of ``quat_AB`` (wxyz). Time: mean
    of the samples' times, s.

    Args:
        state: the filter's window.
        t_now: the caller's time, s; with ``max_age_s``, a window whose newest sample is older
            than ``t_now - max_age_s`` gives ``valid=False`` (an occluded tag must not leave a
            pose that looks current).
        max_age_s: oldest acceptable age of the newest sample, s (None: no check).
    """
    stale = (
        t_now is not None
        and max_age_s is not None
        and bool(state.samples)
        and t_now - state.samples[-1].t > max_age_s
    )
    if not state.samples or stale:
        return PoseMeasurement(
            t=float(t_now) if t_now is not None else 0.0,
            valid=False,
            p_AB=np.zeros(3),
            quat_AB=np.array([1.0, 0.0, 0.0, 0.0]),
        )
    p = np.array([s.p_AB for s in state.samples], dtype=float)  # (n, 3)
    q = np.array([s.quat_AB for s in state.samples], dtype=float)  # (n, 4) wxyz
    q_mean = Rotation.from_quat(q, scalar_first=True).mean().as_quat(scalar_first=True)
    if q_mean[0] < 0.0:
        q_mean = -q_mean
    last = state.samples[-1]
    return PoseMeasurement(
        t=float(np.mean([s.t for s in state.samples])),
        p_AB=p.mean(axis=0),
        quat_AB=q_mean,
        frame=last.frame,
        reference=last.reference,
    )
