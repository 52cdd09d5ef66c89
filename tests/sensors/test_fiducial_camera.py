"""The rendered fiducial camera and its fast stand-in: timing, validity, noise, fitting."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is first imported: headless EGL

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError, ModelError
from inhand.models.fiducials import PinholeCamera, add_camera, add_tag, camera_quat_looking_at
from inhand.sensors.fiducial_camera import (
    FiducialCameraConfig,
    FiducialCameraSensor,
    NoisyPoseConfig,
    NoisyPoseSensor,
    PoseNoiseProfile,
    fit_noise_profile,
    pose_error_C,
    tag_pose_in_camera,
)
from inhand.sensors.readings import PoseMeasurement

W, H = 320, 240
TAG = 0.04


def _scene() -> mujoco.MjModel:
    """A tagged box seen 0.4 m away at 25 deg, plus a mocap occluder parked out of view."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = 0.002
    spec.worldbody.add_light(
        pos=[0, 0, 2], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, castshadow=0
    )
    body = spec.worldbody.add_body(name="obj", pos=[0, 0, 0.03], quat=[0.98, 0, 0, 0.2])
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03] * 3, rgba=[0.6, 0.5, 0.4, 1])
    add_tag(spec, body, name="tag", tag_id=4, tag_size_m=TAG, pos=[0, 0, 0.03])
    occ = spec.worldbody.add_body(name="occluder", mocap=True, pos=[1.0, 1.0, 1.0])
    occ.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.05, 0.005], rgba=[0.2, 0.2, 0.8, 1])
    target = np.array([0.0, 0.0, 0.06])
    eye = target + 0.4 * np.array([0.0, -np.sin(0.44), np.cos(0.44)])
    cam = PinholeCamera(name="cam", fovy_deg=45.0, width=W, height=H)
    add_camera(spec, spec.worldbody, cam, pos=eye, quat_wxyz=camera_quat_looking_at(eye, target))
    return spec.compile()


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return _scene()


def _camera(model: mujoco.MjModel, **kw: object) -> FiducialCameraSensor:
    cfg = dict(name="cam_pose", camera="cam", tag_id=4, tag_size_m=TAG, width=W, height=H)
    cfg.update(kw)
    return FiducialCameraSensor(FiducialCameraConfig(**cfg), model)  # type: ignore[arg-type]


def _run(model, data, sensor, rng, t_end: float) -> list[PoseMeasurement]:
    out = []
    while data.time < t_end - 1e-12:
        out.append(sensor.read(data, rng))
        data.time += model.opt.timestep
    return out


def test_config_is_validated() -> None:
    with pytest.raises(ConfigError, match="tag_id"):
        FiducialCameraConfig(name="c", camera="cam", tag_id=600, tag_size_m=0.05)
    with pytest.raises(ConfigError, match="pixel_noise_std"):
        FiducialCameraConfig(name="c", camera="cam", tag_id=1, tag_size_m=0.05, pixel_noise_std=-1)
    with pytest.raises(ConfigError, match="tag_size_m"):
        FiducialCameraConfig(name="c", camera="cam", tag_id=1, tag_size_m=0.0)


def test_an_unknown_camera_lists_the_cameras(model) -> None:
    with pytest.raises(ModelError, match=r"'nope'.*cameras: cam"):
        _camera(model, camera="nope")
    with pytest.raises(ModelError, match="cameras: cam"):
        NoisyPoseSensor(
            NoisyPoseConfig(name="f", camera="nope", tag_site="tag", tag_id=4, tag_size_m=TAG),
            model,
        )


def test_frames_are_rendered_at_the_rate_and_delivered_after_the_latency(model) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    sensor = _camera(model, latency_s=0.05)
    try:
        readings = _run(model, data, sensor, np.random.default_rng(0), t_end=0.2)
    finally:
        sensor.close()
    # 30 Hz over 0.2 s: frames at 0, 1/30, ..., 6/30 -> 6 frames started before 0.2 s.
    assert sensor.frames_rendered == 6
    times = np.arange(len(readings)) * model.opt.timestep
    first_valid = next(i for i, r in enumerate(readings) if r.valid)
    assert times[first_valid] == pytest.approx(0.05, abs=1.5e-3)
    assert all(not r.valid for r in readings[:first_valid])
    delivered = [r for r in readings if r.valid]
    ages = [times[i] - r.t for i, r in enumerate(readings) if r.valid]
    assert min(ages) >= 0.05 - 1e-9 and max(ages) < 0.05 + 1 / 30 + 1e-9
    X = tag_pose_in_camera(model, data, camera="cam", site="tag")
    err = pose_error_C(delivered[-1], X)
    assert np.linalg.norm(err[:3]) < 3e-3 and np.degrees(np.linalg.norm(err[3:])) < 2.0
    assert delivered[-1].reference == "cam_optical" and delivered[-1].frame == "tag36h11_4"
    assert sensor.last_frame is not None and sensor.last_frame.shape == (H, W)
    assert sensor.last_detection is not None and sensor.last_detection.corners_px.shape == (4, 2)


def test_pixel_noise_makes_the_static_pose_vary_and_none_repeats_it(model) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rng = np.random.default_rng(1)
    quiet, noisy = _camera(model, pixel_noise_std=0.0), _camera(model, pixel_noise_std=4.0)
    try:
        p_quiet = [quiet.detect(quiet.capture(data, rng), 0.0).X_CT[:3, 3] for _ in range(3)]
        p_noisy = [noisy.detect(noisy.capture(data, rng), 0.0).X_CT[:3, 3] for _ in range(5)]
    finally:
        quiet.close()
        noisy.close()
    assert np.ptp(p_quiet, axis=0).max() == 0.0
    spread = np.std(p_noisy, axis=0)
    assert spread[2] > 1e-6  # depth varies
    assert spread[2] > spread[0] and spread[2] > spread[1]  # and dominates (s2 Sec. II)


def test_an_occluded_tag_gives_invalid_readings_not_a_stale_pose(model) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rng = np.random.default_rng(2)
    sensor = _camera(model, latency_s=0.0)
    fast = NoisyPoseSensor(
        NoisyPoseConfig(
            name="f",
            camera="cam",
            tag_site="tag",
            tag_id=4,
            tag_size_m=TAG,
            width=W,
            height=H,
            latency_s=0.0,
        ),
        model,
    )
    try:
        r0, f0 = sensor.read(data, rng), fast.read(data, rng)
        assert r0.valid and f0.valid
        data.mocap_pos[0] = [0.0, -0.05, 0.2]  # between the camera and the tag
        mujoco.mj_forward(model, data)
        data.time = 0.04
        r1, f1 = sensor.read(data, rng), fast.read(data, rng)
    finally:
        sensor.close()
    assert r1.t == pytest.approx(0.04) and not r1.valid
    assert f1.t == pytest.approx(0.04) and not f1.valid
    assert not fast.visible(data)


def test_fit_recovers_a_known_noise_profile() -> None:
    rng = np.random.default_rng(3)
    std = np.array([1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-4])
    corr = np.eye(6)
    corr[0, 2] = corr[2, 0] = 0.6
    cov = corr * np.outer(std, std)
    R0 = Rotation.from_euler("xyz", [0.3, -0.2, 1.0])
    p0 = np.array([0.01, 0.02, 0.5])
    readings = []
    for k, e in enumerate(rng.multivariate_normal(np.zeros(6), cov, size=4000)):
        q = (Rotation.from_rotvec(e[3:]) * R0).as_quat(scalar_first=True)
        readings.append(PoseMeasurement(t=k / 30, p_AB=p0 + e[:3], quat_AB=q))
    readings.append(PoseMeasurement(t=0.0, valid=False, p_AB=np.zeros(3), quat_AB=np.eye(4)[0]))
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = R0.as_matrix(), p0
    prof = fit_noise_profile(readings, X_CT_true=X)
    assert np.asarray(prof.std) == pytest.approx(std, rel=0.06)
    assert prof.correlation[0][2] == pytest.approx(0.6, abs=0.05)
    assert abs(prof.correlation[1][4]) < 0.06
    assert prof.dropout_prob == pytest.approx(1 / 4001)
    assert np.abs(prof.bias) == pytest.approx(np.zeros(6), abs=4 * std.max() / np.sqrt(4000))


def test_the_fast_sensor_reproduces_its_profile(model) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    std = (2e-4, 1e-4, 8e-4, 1e-3, 1.5e-3, 3e-4)
    profile = PoseNoiseProfile(bias=(0, 0, 1e-3, 0, 0, 0), std=std)
    fast = NoisyPoseSensor(
        NoisyPoseConfig(
            name="f",
            camera="cam",
            tag_site="tag",
            tag_id=4,
            tag_size_m=TAG,
            width=W,
            height=H,
            rate_hz=500.0,
            latency_s=0.0,
            noise=profile,
        ),
        model,
    )
    readings = _run(model, data, fast, np.random.default_rng(4), t_end=2.0)
    X = tag_pose_in_camera(model, data, camera="cam", site="tag")
    E = np.array([pose_error_C(r, X) for r in readings])
    assert len(E) == 1000
    assert E.std(axis=0) == pytest.approx(std, rel=0.1)
    assert E.mean(axis=0)[2] == pytest.approx(1e-3, abs=1e-4)


def test_profile_validation() -> None:
    with pytest.raises(ConfigError, match="correlation"):
        PoseNoiseProfile(correlation=tuple(tuple(2.0 for _ in range(6)) for _ in range(6)))
    with pytest.raises(ConfigError, match="std"):
        PoseNoiseProfile(std=(-1.0,) * 6)
    with pytest.raises(ConfigError, match="dropout_prob"):
        PoseNoiseProfile(dropout_prob=1.0)
