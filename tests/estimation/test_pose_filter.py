"""The sliding-window pose filter on synthetic readings with known truth."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError, SensorError
from inhand.estimation.pose_filter import (
    PoseFilterState,
    filtered_pose,
    initial_pose_filter,
    update_pose_filter,
)
from inhand.sensors.readings import PoseMeasurement

Q0 = Rotation.from_euler("xyz", [0.4, -0.3, 2.0]).as_quat(scalar_first=True)


def _reading(t: float, p, q=Q0, valid: bool = True, frame: str = "tag") -> PoseMeasurement:
    return PoseMeasurement(
        t=t,
        valid=valid,
        p_AB=np.asarray(p, float),
        quat_AB=np.asarray(q, float),
        frame=frame,
        reference="cam",
    )


def test_the_window_keeps_the_newest_valid_samples() -> None:
    s = initial_pose_filter(3)
    for k in range(5):
        s = update_pose_filter(s, _reading(k * 0.1, [k, 0, 0]))
    s = update_pose_filter(s, _reading(0.5, [100, 0, 0], valid=False))
    assert [r.p_AB[0] for r in s.samples] == [2, 3, 4]
    f = filtered_pose(s)
    assert f.valid and f.p_AB == pytest.approx([3.0, 0, 0])
    assert f.t == pytest.approx(0.3)  # mean sample time: the window's lag


def test_a_repeated_reading_enters_once() -> None:
    s = initial_pose_filter(4)
    r = _reading(0.1, [1, 2, 3])
    for _ in range(5):  # the control loop sees the same sample every tick
        s = update_pose_filter(s, r)
    s = update_pose_filter(s, _reading(0.2, [3, 2, 1]))
    assert len(s.samples) == 2
    assert filtered_pose(s).p_AB == pytest.approx([2, 2, 2])


def test_empty_window_is_invalid_and_a_new_frame_pair_restarts() -> None:
    s = initial_pose_filter(5)
    assert not filtered_pose(s).valid
    s = update_pose_filter(s, _reading(0.0, [1, 0, 0]))
    s = update_pose_filter(s, _reading(0.1, [0, 1, 0], frame="other"))
    assert len(s.samples) == 1 and filtered_pose(s).frame == "other"


def test_rotation_mean_of_symmetric_perturbations_is_the_centre_and_sign_free() -> None:
    R0 = Rotation.from_quat(Q0, scalar_first=True)
    s = initial_pose_filter(4)
    for k, (axis, sign) in enumerate([(0, 1), (0, -1), (2, 1), (2, -1)]):
        v = np.zeros(3)
        v[axis] = sign * 0.05
        q = (Rotation.from_rotvec(v) * R0).as_quat(scalar_first=True)
        if k % 2:
            q = -q  # the same rotation, the other hemisphere
        s = update_pose_filter(s, _reading(0.1 * k, [0, 0, 0], q))
    q_mean = filtered_pose(s).quat_AB
    angle = (Rotation.from_quat(q_mean, scalar_first=True) * R0.inv()).magnitude()
    assert angle < 1e-9
    assert q_mean[0] >= 0.0


@pytest.mark.parametrize("window", [10, 20])
def test_white_noise_std_drops_by_sqrt_window(window: int) -> None:
    rng = np.random.default_rng(window)
    R0 = Rotation.from_quat(Q0, scalar_first=True)
    sigma_p, sigma_r = 1e-3, 2e-3
    s = initial_pose_filter(window)
    raw, filt = [], []
    for k in range(3000):
        e = rng.standard_normal(6)
        q = (Rotation.from_rotvec(sigma_r * e[3:]) * R0).as_quat(scalar_first=True)
        s = update_pose_filter(s, _reading(k / 30, sigma_p * e[:3], q))
        if len(s.samples) == window:
            f = filtered_pose(s)
            rot = (Rotation.from_quat(f.quat_AB, scalar_first=True) * R0.inv()).as_rotvec()
            filt.append(np.concatenate([f.p_AB, rot]))
        raw.append(np.concatenate([sigma_p * e[:3], sigma_r * e[3:]]))
    raw, filt = np.asarray(raw), np.asarray(filt)
    # Each output is the mean of its window (rotation: chordal mean ~ rotvec mean at mrad).
    window_mean = np.mean(raw[-window:], axis=0)
    assert filt[-1][:3] == pytest.approx(window_mean[:3], abs=1e-15)
    assert filt[-1][3:] == pytest.approx(window_mean[3:], abs=1e-8)
    # So white noise drops by sqrt(window); pooled over the six axes (sliding windows overlap,
    # so ~3000 / window independent outputs per axis).
    ratio = np.std(raw, axis=0) / np.std(filt, axis=0)
    assert float(np.mean(ratio)) == pytest.approx(np.sqrt(window), rel=0.08)


def test_state_is_validated() -> None:
    with pytest.raises(ConfigError, match="window"):
        initial_pose_filter(0)
    with pytest.raises(ConfigError, match="valid readings"):
        PoseFilterState(window=2, samples=(_reading(0, [0, 0, 0], valid=False),))


def test_a_malformed_valid_reading_raises_naming_it() -> None:
    state = initial_pose_filter(3)
    with pytest.raises(SensorError, match="finite"):
        update_pose_filter(state, _reading(0.1, [0.0, np.nan, 0.0]))
    bad_quat = PoseMeasurement(
        t=0.2, p_AB=np.zeros(3), quat_AB=np.array([2.0, 0.0, 0.0, 0.0]), frame="tag"
    )
    with pytest.raises(SensorError, match="unit length"):
        update_pose_filter(state, bad_quat)


def test_a_window_older_than_max_age_is_invalid_not_stale() -> None:
    state = initial_pose_filter(3)
    for k in range(3):
        state = update_pose_filter(state, _reading(0.1 * k, [0.01 * k, 0.0, 0.5]))
    fresh = filtered_pose(state, t_now=0.25, max_age_s=0.1)
    assert fresh.valid and fresh.p_AB[0] == pytest.approx(0.01)
    # the tag is occluded from t = 0.2 s: invalid readings do not enter, the window ages
    state = update_pose_filter(state, _reading(0.3, [9.0, 9.0, 9.0], valid=False))
    old = filtered_pose(state, t_now=0.5, max_age_s=0.1)
    assert not old.valid and old.t == pytest.approx(0.5)
    assert filtered_pose(state).valid  # without an age limit the window is still served
