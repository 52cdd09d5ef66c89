"""AprilTag 36h11 images and the pinhole camera: checked against the AprilTag detector."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is first imported: headless EGL

import math

import mujoco
import numpy as np
import pytest
from pupil_apriltags import Detector

from inhand.errors import ConfigError
from inhand.models.fiducials import (
    R_CAMERA_OPTICAL,
    PinholeCamera,
    add_camera,
    add_tag,
    camera_quat_looking_at,
    tag36h11_cells,
    tag36h11_image,
    tag_detector,
)


@pytest.fixture(scope="module")
def detector() -> Detector:
    return tag_detector(families="tag36h11", quad_decimate=1.0)


def _data_bits(tag_id: int) -> np.ndarray:
    return tag36h11_cells(tag_id)[2:8, 2:8]


def test_cells_have_the_quiet_zone_and_black_border() -> None:
    c = tag36h11_cells(5)
    assert c.shape == (10, 10)
    ring0 = np.concatenate([c[0], c[-1], c[:, 0], c[:, -1]])
    ring1 = np.concatenate([c[1, 1:9], c[8, 1:9], c[1:9, 1], c[1:9, 8]])
    assert ring0.all() and not ring1.any()


def test_codes_are_at_least_11_bits_apart_under_rotation() -> None:
    """36h11 guarantees a minimum Hamming distance of 11 between ids, in any rotation."""
    base = _data_bits(0)
    for other in range(1, 25):
        bits = _data_bits(other)
        d = min(int(np.sum(base != np.rot90(bits, k))) for k in range(4))
        assert d >= 11, (other, d)


@pytest.mark.parametrize("tag_id", [0, 1, 42, 586])
def test_the_detector_reads_the_generated_id_in_every_rotation(detector, tag_id: int) -> None:
    img = np.pad(tag36h11_image(tag_id, pixels_per_cell=6), 30, constant_values=255)
    for k in range(4):
        found = detector.detect(np.ascontiguousarray(np.rot90(img, k)))
        assert [d.tag_id for d in found] == [tag_id]
        assert found[0].hamming == 0


def test_bad_tag_ids_are_refused() -> None:
    with pytest.raises(ConfigError, match="587"):
        tag36h11_cells(587)
    with pytest.raises(ConfigError, match="tag_id"):
        tag36h11_image(-1)


def test_intrinsics_follow_the_vertical_field_of_view() -> None:
    cam = PinholeCamera(name="c", fovy_deg=90.0, width=640, height=480)
    assert cam.fy == pytest.approx(240.0)
    assert cam.intrinsics == pytest.approx((240.0, 240.0, 320.0, 240.0))
    with pytest.raises(ConfigError, match="fovy_deg"):
        PinholeCamera(name="c", fovy_deg=180.0)
    with pytest.raises(ConfigError, match="width"):
        PinholeCamera(name="c", width=8)


def test_look_at_points_the_camera_minus_z_at_the_target() -> None:
    eye, target = np.array([0.3, -0.2, 0.9]), np.array([0.0, 0.1, 0.1])
    q = camera_quat_looking_at(eye, target)
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q)
    view = -R.reshape(3, 3)[:, 2]
    assert view == pytest.approx((target - eye) / np.linalg.norm(target - eye), abs=1e-12)
    with pytest.raises(ConfigError, match="parallel"):
        camera_quat_looking_at([0, 0, 1], [0, 0, 0], up=[0, 0, 1])


def test_a_rendered_tag_is_detected_with_its_id_pose_and_centre_pixel(detector) -> None:
    """Texture orientation, tag frame and intrinsics together: the detector agrees with truth."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.worldbody.add_light(
        pos=[0, 0, 2], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, castshadow=0
    )
    body = spec.worldbody.add_body(name="obj", pos=[0.02, -0.01, 0.03], quat=[0.95, 0.1, 0.05, 0.3])
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03] * 3, rgba=[0.6, 0.5, 0.4, 1])
    mount = add_tag(spec, body, name="tag", tag_id=11, tag_size_m=0.04, pos=[0, 0, 0.03])
    cam = PinholeCamera(name="cam", fovy_deg=45.0, width=320, height=240)
    eye = np.array([0.0, -0.15, 0.4])
    add_camera(spec, spec.worldbody, cam, pos=eye, quat_wxyz=camera_quat_looking_at(eye, [0, 0, 0]))
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with mujoco.Renderer(model, height=cam.height, width=cam.width) as r:
        r.update_scene(data, camera="cam")
        grey = (r.render().astype(float) @ [0.299, 0.587, 0.114]).round().astype(np.uint8)
    found = detector.detect(
        grey, estimate_tag_pose=True, camera_params=cam.intrinsics, tag_size=mount.tag_size_m
    )
    assert [d.tag_id for d in found] == [11]
    det = found[0]
    cid, sid = model.camera("cam").id, model.site("tag").id
    R_WC = data.cam_xmat[cid].reshape(3, 3) @ R_CAMERA_OPTICAL
    p_C = R_WC.T @ (data.site_xpos[sid] - data.cam_xpos[cid])
    R_CT = R_WC.T @ data.site_xmat[sid].reshape(3, 3)
    # The site projects onto the detected centre: the intrinsics are right.
    uv = (cam.K @ p_C)[:2] / p_C[2]
    assert np.linalg.norm(uv - det.center) < 0.5
    # Detector frame (y down, z into the tag) = T turned 180 deg about x.
    R_err = det.pose_R.T @ R_CT @ np.diag([1.0, -1.0, -1.0])
    angle = math.degrees(math.acos(np.clip((np.trace(R_err) - 1) / 2, -1, 1)))
    assert angle < 1.5
    assert np.linalg.norm(det.pose_t.ravel() - p_C) < 3e-3


def test_the_detector_is_freed_before_its_tag_families() -> None:
    # pupil-apriltags 1.0.4 frees the families first, then the detector reads them (heap
    # corruption that aborted about one test run in three): ours must free in the safe order.
    calls: list[str] = []

    class _Recorder:
        def __getattr__(self, name: str) -> object:
            def call(*_: object) -> None:
                calls.append(name)

            call.restype = None  # type: ignore[attr-defined]
            return call

    detector = tag_detector(families="tag36h11")
    real_libc, real_ptr = detector.libc, detector.tag_detector_ptr
    detector.libc = _Recorder()
    detector.__del__()
    assert calls == ["apriltag_detector_destroy", "tag36h11_destroy"]
    assert detector.tag_detector_ptr is None
    detector.__del__()  # a second call (the interpreter's own) frees nothing more
    assert calls == ["apriltag_detector_destroy", "tag36h11_destroy"]
    # free the real resources in the safe order
    detector.libc, detector.tag_detector_ptr = real_libc, real_ptr
    detector.__del__()
