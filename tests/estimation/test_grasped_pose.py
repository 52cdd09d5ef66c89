"""The grasp-relative pose window: lag-free on a held object, rigid with the tips when stale."""

from __future__ import annotations

import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.estimation.blob_window import BlobWindow, BlobWindowConfig
from inhand.estimation.grasped_pose import GraspedPoseConfig, GraspedPoseFilter
from inhand.sensors.readings import PoseMeasurement, TactileImage
from inhand.spatial.rotations import axis_angle_to_matrix, matrix_to_quat
from inhand.spatial.transforms import make

X_BC = make(axis_angle_to_matrix([1.0, 0.0, 0.0], np.pi), [0.0, 0.0, 1.0])  # looking down
X_TO = make(np.eye(3), [0.08, 0.0, 0.03])  # the object seen from a tip, fixed while held


def _tip(t: float, v: float) -> np.ndarray:
    """A tip moving along x at v m/s."""
    return make(np.eye(3), [v * t, 0.0, 0.4])


def _reading(t: float, X_BO: np.ndarray, rng: np.random.Generator, std: float) -> PoseMeasurement:
    X_CO = np.linalg.inv(X_BC) @ X_BO
    return PoseMeasurement(
        t=t, p_AB=X_CO[:3, 3] + rng.normal(0.0, std, 3), quat_AB=matrix_to_quat(X_CO[:3, :3])
    )


def _run(reference: str, *, lose_after_s: float = np.inf) -> tuple[GraspedPoseFilter, float]:
    f = GraspedPoseFilter(GraspedPoseConfig(window=20, reference=reference), X_BC)  # type: ignore[arg-type]
    rng = np.random.default_rng(3)
    v, t_end = 0.05, 2.0
    for k in range(int(t_end * 125) + 1):
        t = k / 125
        f.record_tips(t, [_tip(t, v)])
        if k % 4 == 0 and t <= lose_after_s:  # ~30 Hz camera, capture times on the ticks
            f.add(_reading(t, _tip(t, v) @ X_TO, rng, 0.0005))
    est = f.estimate(t_end, [_tip(t_end, v)])
    truth = _tip(t_end, v) @ X_TO
    return f, float(np.linalg.norm(est.X_BO[:3, 3] - truth[:3, 3]))


def test_the_tip_window_does_not_lag_a_moving_held_object() -> None:
    _, err_tips = _run("tips")
    _, err_base = _run("base")
    assert err_tips < 0.0005  # noise / sqrt(20) scale, no lag
    assert err_base == pytest.approx(0.05 * 19 * 4 / 125 / 2, rel=0.1)  # half the window


def test_a_stale_window_keeps_the_object_on_the_tips() -> None:
    f, err = _run("tips", lose_after_s=1.0)
    est = f.estimate(2.0, [_tip(2.0, 0.05)])
    assert not est.fresh and est.age_s == pytest.approx(1.0, abs=0.04)
    assert err < 0.0005  # the object moved 5 cm with the tips while unseen


def test_samples_outside_the_tip_history_are_refused() -> None:
    f = GraspedPoseFilter(GraspedPoseConfig(), X_BC)
    assert not f.add(_reading(0.0, np.eye(4), np.random.default_rng(0), 0.0))  # no tips yet
    f.record_tips(1.0, [np.eye(4)])
    assert not f.add(_reading(0.5, np.eye(4), np.random.default_rng(0), 0.0))
    assert not f.estimate(1.0, [np.eye(4)]).valid


def test_bad_settings_name_the_value() -> None:
    with pytest.raises(ConfigError, match="reference"):
        GraspedPoseConfig(reference="camera")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="window"):
        GraspedPoseConfig(window=0)
    with pytest.raises(ConfigError, match="X_BC"):
        GraspedPoseFilter(GraspedPoseConfig(), np.eye(3))


def _image(t: float, force: float) -> TactileImage:
    f = np.zeros((16, 16))
    f[7:9, 9:11] = force / 4.0  # a 2 x 2 blob centred at (+2, 0) taxels from the pad centre
    return TactileImage(t=t, force_n=f, pitch_m=0.005)


def test_the_blob_window_averages_force_and_sees_a_lost_contact_at_once() -> None:
    w = BlobWindow(BlobWindowConfig(window=4, contact_force_n=0.3))
    for k, force in enumerate([8.0, 10.0, 12.0, 10.0]):
        assert w.add(_image(0.1 * k, force))
    assert not w.add(_image(0.3, 99.0))  # not newer
    c = w.contact()
    assert c.in_contact and c.force_n == pytest.approx(10.0)
    np.testing.assert_allclose(c.centroid_P, [0.010, 0.0], atol=1e-12)
    w.add(_image(0.4, 0.0))
    c = w.contact()
    assert not c.in_contact and c.force_n == pytest.approx((10 + 12 + 10) / 4)
