"""A fiducial camera: the 6D pose of an AprilTag from a rendered, noisy image (s2 Sec. II).

s2 estimates the object's pose from the four corner keypoints of a fiducial marker seen by a
calibrated monocular camera at 30 Hz, "standard pose detection from planar targets"; its
Table I gives the static spread. :class:`FiducialCameraSensor` reproduces that chain:

    render (MuJoCo offscreen, at the sampling instants only) -> greyscale -> pixel noise
    (:class:`~inhand.sensors.stages.GaussianNoise`) -> 8-bit quantise and clip -> AprilTag
    detection (``pupil-apriltags``) -> pose -> :class:`~inhand.sensors.stages.SampleAndDelay`.

The pose is the AprilTag library's own estimate from the detected corners and the camera
intrinsics (``estimate_tag_pose``: homography initialisation refined by orthogonal iteration,
the better of its two local minima), not a PnP of ours. It is reported as the tag frame T (see
:mod:`inhand.models.fiducials`: z out of the face, x right and y up on the printed image) in the
camera's optical frame C (x right, y down, z forward), so ``PoseMeasurement.p_AB`` is p_CT and
``quat_AB`` is q_CT. A sample with no detection of the configured id (occlusion, out of view,
too oblique, too noisy) is ``valid=False``: never a stale pose.

:class:`NoisyPoseSensor` is the fast stand-in for long sweeps: the true pose from the simulator,
an occlusion and field-of-view test by ray casting, and Gaussian noise whose profile
(:class:`PoseNoiseProfile`) is fitted to what the rendered chain measured
(:func:`fit_noise_profile`), with the same rate, latency and validity behaviour.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from inhand.checks import check_fields
from inhand.errors import ConfigError, ModelError
from inhand.models.fiducials import R_CAMERA_OPTICAL, TAG36H11_COUNT, PinholeCamera, tag_detector
from inhand.sensors.readings import PoseMeasurement
from inhand.sensors.sampled import SampledSensor
from inhand.sensors.stages import GaussianNoise, Sample

__all__ = [
    "FiducialCameraConfig",
    "FiducialCameraSensor",
    "NoisyPoseConfig",
    "NoisyPoseSensor",
    "PoseNoiseProfile",
    "TagDetection",
    "TagView",
    "camera_pose_W",
    "fit_noise_profile",
    "pose_error_C",
    "tag_pose_in_camera",
]

FloatArray = NDArray[np.float64]
_LUMA = np.array([0.299, 0.587, 0.114])
"""ITU-R BT.601 weights: the grey value a monochrome sensor behind no filter would see."""


def _camera_id(model: mujoco.MjModel, camera: str) -> int:
    i = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera))
    if i < 0:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, k) for k in range(model.ncam)]
        shown = ", ".join(n for n in names if n) or "(none)"
        raise ModelError(f"no camera named {camera!r} in the model; cameras: {shown}")
    return i


def _pinhole(model: mujoco.MjModel, cid: int, view: TagView) -> PinholeCamera:
    """The intrinsics of the model's camera ``cid`` (its fovy) at the view's image size."""
    return PinholeCamera(
        name=view.camera, fovy_deg=float(model.cam_fovy[cid]), width=view.width, height=view.height
    )


def camera_pose_W(model: mujoco.MjModel, data: mujoco.MjData, camera: str) -> FloatArray:
    """X_WC: pose of the camera's optical frame C in the world, 4 x 4 (needs mj_forward)."""
    cid = _camera_id(model, camera)
    X = np.eye(4)
    X[:3, :3] = np.asarray(data.cam_xmat[cid]).reshape(3, 3) @ R_CAMERA_OPTICAL
    X[:3, 3] = data.cam_xpos[cid]
    return X


def tag_pose_in_camera(
    model: mujoco.MjModel, data: mujoco.MjData, *, camera: str, site: str
) -> FloatArray:
    """Ground truth X_CT: the tag frame T (site ``site``) in the optical frame C, 4 x 4."""
    sid = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site))
    if sid < 0:
        raise ModelError(f"no site named {site!r} in the model (the tag frame)")
    X_WC = camera_pose_W(model, data, camera)
    X_WT = np.eye(4)
    X_WT[:3, :3] = np.asarray(data.site_xmat[sid]).reshape(3, 3)
    X_WT[:3, 3] = data.site_xpos[sid]
    X_CW = np.eye(4)
    X_CW[:3, :3] = X_WC[:3, :3].T
    X_CW[:3, 3] = -X_WC[:3, :3].T @ X_WC[:3, 3]
    return X_CW @ X_WT


def pose_error_C(reading: PoseMeasurement, X_CT_true: FloatArray) -> FloatArray:
    """[dp (m), dtheta (rad)] in C: dp = p - p_true, R = exp([dtheta]) R_true."""
    R = Rotation.from_quat(reading.quat_AB, scalar_first=True).as_matrix()
    dth = Rotation.from_matrix(R @ X_CT_true[:3, :3].T).as_rotvec()
    return np.concatenate([np.asarray(reading.p_AB) - X_CT_true[:3, 3], dth])


def _invalid(t: float, frame: str, reference: str) -> PoseMeasurement:
    return PoseMeasurement(
        t=t,
        valid=False,
        p_AB=np.zeros(3),
        quat_AB=np.array([1.0, 0, 0, 0]),
        frame=frame,
        reference=reference,
    )


@dataclass(frozen=True, kw_only=True)
class TagView:
    """What both tag-pose sensors are configured with: the tag, the camera's image and timing.

    Attributes:
        name: sensor name, the key of its reading in an Observation.
        camera: the MuJoCo camera's name (its ``fovy`` with ``width`` x ``height`` gives the
            intrinsics, :class:`~inhand.models.fiducials.PinholeCamera`); the reference frame C
            is its optical frame.
        tag_id: the tag's id in tag36h11; detections of other ids are ignored.
        tag_size_m: edge of the tag's black square, m.
        width: image width, px. Default 640 (VGA, a common machine-vision camera of s2's era).
        height: image height, px. Default 480.
        rate_hz: frame rate, Hz (s2: 30 Hz, "the full camera frame rate").
        latency_s: from exposure to delivery, s. Default 0.05: our estimate of a 30 Hz camera
            pipeline (half an exposure + readout/transfer ~1 frame + detection), not from s2.
    """

    name: str
    camera: str
    tag_id: int
    tag_size_m: float
    width: int = 640
    height: int = 480
    rate_hz: float = 30.0
    latency_s: float = 0.05

    def __post_init__(self) -> None:
        who = type(self).__name__
        for field_name in ("name", "camera"):
            if not getattr(self, field_name):
                raise ConfigError(f"{who}.{field_name} must be a non-empty name")
        if not (isinstance(self.tag_id, int) and 0 <= self.tag_id < TAG36H11_COUNT):
            raise ConfigError(
                f"{who}.tag_id must be in [0, {TAG36H11_COUNT - 1}], got {self.tag_id!r}"
            )
        check_fields(self, positive=("tag_size_m",))
        PinholeCamera(name=self.camera, width=self.width, height=self.height)  # checks the size
        check_fields(self, positive=("rate_hz",), non_negative=("latency_s",))

    @property
    def frame(self) -> str:
        """Name of the measured frame T."""
        return f"tag36h11_{self.tag_id}"

    @property
    def reference(self) -> str:
        """Name of the reference frame C."""
        return f"{self.camera}_optical"


@dataclass(frozen=True, kw_only=True)
class FiducialCameraConfig(TagView):
    """A monocular camera that reports the pose of one AprilTag 36h11.

    Attributes (beyond :class:`TagView`'s name, camera, tag, image size and timing):
        pixel_noise_std: temporal noise of a pixel, in 8-bit grey levels (DN). Default 2 DN:
            shot noise of a machine-vision CMOS pixel at half of a ~10 000 e- full well is
            sqrt(5000) e- = 0.7 % of full scale = 1.8 DN, plus a few e- read noise. Without it
            a rendered static scene gives the same image every frame and zero spread.
        quad_decimate: the detector's quad decimation (1 = full resolution: best corners).
        max_hamming: most bit errors a detection may have had corrected to be accepted.
    """

    pixel_noise_std: float = 2.0
    quad_decimate: float = 1.0
    max_hamming: int = 1

    def __post_init__(self) -> None:
        super().__post_init__()
        check_fields(self, non_negative=("pixel_noise_std",))
        if not (math.isfinite(self.quad_decimate) and self.quad_decimate >= 1.0):
            raise ConfigError(f"quad_decimate must be >= 1, got {self.quad_decimate!r}")
        if self.max_hamming not in (0, 1, 2):
            raise ConfigError(f"max_hamming must be 0, 1 or 2, got {self.max_hamming!r}")


@dataclass(frozen=True, kw_only=True)
class TagDetection:
    """One detection of the configured tag in a frame (for overlays and diagnostics).

    Attributes:
        t: time the frame was taken, s.
        corners_px: (4, 2) corner pixels (u right, v down), in the detector's order
            (counter-clockwise around the tag as seen, starting bottom-left of the image of T).
        center_px: (2,) the tag centre, px.
        X_CT: the estimated pose of T in C, 4 x 4.
        hamming: bits corrected.
        decision_margin: the detector's decoding margin.
    """

    t: float
    corners_px: FloatArray
    center_px: FloatArray
    X_CT: FloatArray
    hamming: int
    decision_margin: float


class FiducialCameraSensor(
    SampledSensor[FiducialCameraConfig, "TagDetection | None", PoseMeasurement]
):
    """Renders, detects and measures the tag pose at ``rate_hz``; see the module docstring.

    Args:
        config: the camera configuration.
        model: the compiled model holding the camera; its offscreen buffer must be at least
            ``width`` x ``height`` (``models.fiducials.add_camera`` sees to it).

    Raises:
        ModelError: no camera of that name (the message lists the cameras), or an offscreen
            buffer smaller than the image.
        SensorError: a rate above the physics rate.

    Attributes:
        camera: the pinhole intrinsics used for the pose.
        last_frame: the last (noisy, greyscale) image detected on, or None before the first.
        last_detection: the detection in ``last_frame``, or None (not found / no frame yet).
    """

    def __init__(self, config: FiducialCameraConfig, model: mujoco.MjModel) -> None:
        self._model = model
        cid = _camera_id(model, config.camera)
        if np.any(np.asarray(model.cam_sensorsize[cid]) > 0):
            raise ModelError(
                f"camera {config.camera!r} is defined by sensor size / focal length; "
                "this sensor supports fovy cameras (models.fiducials.add_camera)"
            )
        off = model.vis.global_
        if config.width > off.offwidth or config.height > off.offheight:
            raise ModelError(
                f"image {config.width}x{config.height} exceeds the model's offscreen buffer "
                f"{off.offwidth}x{off.offheight}; raise visual.global offwidth/offheight"
            )
        super().__init__(config, model, rate_hz=config.rate_hz, delay_s=config.latency_s)
        self.camera = _pinhole(model, cid, config)
        self._renderer = mujoco.Renderer(model, height=config.height, width=config.width)
        self._detector = tag_detector(families="tag36h11", quad_decimate=config.quad_decimate)
        self._noise = GaussianNoise(config.pixel_noise_std)
        self.last_frame: NDArray[np.uint8] | None = None
        self.last_detection: TagDetection | None = None
        self.frames_rendered = 0

    def close(self) -> None:
        """Free the renderer's GL context."""
        self._renderer.close()

    def capture(self, data: mujoco.MjData, rng: np.random.Generator) -> NDArray[np.uint8]:
        """Render the camera's view now and return the noisy 8-bit greyscale image (H, W).

        ``data`` must have had its kinematics computed (mj_forward or a physics step).
        """
        self._renderer.update_scene(data, camera=self.config.camera)
        rgb = self._renderer.render()
        grey = rgb.astype(float) @ _LUMA
        noisy = self._noise(grey, rng)
        self.frames_rendered += 1
        return np.clip(np.round(noisy), 0, 255).astype(np.uint8)

    def detect(self, image: NDArray[np.uint8], t: float) -> TagDetection | None:
        """The configured tag's detection and pose in ``image``, or None."""
        found = self._detector.detect(
            image,
            estimate_tag_pose=True,
            camera_params=self.camera.intrinsics,
            tag_size=self.config.tag_size_m,
        )
        best = [
            d
            for d in found
            if d.tag_id == self.config.tag_id and d.hamming <= self.config.max_hamming
        ]
        if not best:
            return None
        d = max(best, key=lambda x: float(x.decision_margin))
        X_CT = np.eye(4)
        # The detector's tag frame has y down and z into the tag: T is that frame turned 180
        # deg about x.
        X_CT[:3, :3] = np.asarray(d.pose_R, dtype=float) @ np.diag([1.0, -1.0, -1.0])
        X_CT[:3, 3] = np.asarray(d.pose_t, dtype=float).reshape(3)
        return TagDetection(
            t=t,
            corners_px=np.asarray(d.corners, dtype=float),
            center_px=np.asarray(d.center, dtype=float),
            X_CT=X_CT,
            hamming=int(d.hamming),
            decision_margin=float(d.decision_margin),
        )

    def _invalid(self, t: float) -> PoseMeasurement:
        return _invalid(t, self.config.frame, self.config.reference)

    def _make(self, sample: Sample[TagDetection | None]) -> PoseMeasurement:
        cfg = self.config
        if sample.value is None:
            return _invalid(sample.t, cfg.frame, cfg.reference)
        X = sample.value.X_CT
        return PoseMeasurement(
            t=sample.t,
            p_AB=X[:3, 3].copy(),
            quat_AB=Rotation.from_matrix(X[:3, :3]).as_quat(scalar_first=True),
            frame=cfg.frame,
            reference=cfg.reference,
        )

    def _take(self, data: mujoco.MjData, rng: np.random.Generator) -> TagDetection | None:
        """Render and detect (only when a frame is due; the image noise is drawn then)."""
        image = self.capture(data, rng)
        detection = self.detect(image, float(data.time))
        self.last_frame, self.last_detection = image, detection
        return detection


@dataclass(frozen=True, kw_only=True)
class PoseNoiseProfile:
    """Gaussian pose noise: [dp (m), dtheta (rad)] in C, with R_meas = exp([dtheta]) R_true.

    Attributes:
        bias: (6,) mean error [dp_x, dp_y, dp_z m, dth_x, dth_y, dth_z rad].
        std: (6,) per-axis standard deviation, same units, >= 0.
        correlation: (6, 6) correlation matrix (unit diagonal, symmetric, PSD); identity for
            independent axes.
        dropout_prob: probability that a sample is missed although the tag is in view.
        n_samples: valid samples the profile was fitted on (0 when set by hand).
    """

    bias: tuple[float, ...] = (0.0,) * 6
    std: tuple[float, ...] = (0.0,) * 6
    correlation: tuple[tuple[float, ...], ...] = tuple(
        tuple(1.0 if i == j else 0.0 for j in range(6)) for i in range(6)
    )
    dropout_prob: float = 0.0
    n_samples: int = 0

    def __post_init__(self) -> None:
        bias = tuple(float(v) for v in self.bias)
        std = tuple(float(v) for v in self.std)
        if len(bias) != 6 or not all(math.isfinite(v) for v in bias):
            raise ConfigError(f"bias must be 6 finite values (m, m, m, rad, rad, rad), got {bias}")
        if len(std) != 6 or not all(math.isfinite(v) and v >= 0.0 for v in std):
            raise ConfigError(f"std must be 6 finite values >= 0 (m, rad), got {std}")
        C = np.asarray(self.correlation, dtype=float)
        if (
            C.shape != (6, 6)
            or not np.all(np.isfinite(C))
            or not np.allclose(C, C.T, atol=1e-9)
            or not np.allclose(np.diag(C), 1.0, atol=1e-9)
            or np.linalg.eigvalsh(C).min() < -1e-9
        ):
            raise ConfigError(
                f"correlation must be a symmetric PSD 6x6 matrix with unit diagonal, got {C!r}"
            )
        if not (math.isfinite(self.dropout_prob) and 0.0 <= self.dropout_prob < 1.0):
            raise ConfigError(f"dropout_prob must be in [0, 1), got {self.dropout_prob!r}")
        object.__setattr__(self, "bias", bias)
        object.__setattr__(self, "std", std)
        object.__setattr__(self, "correlation", tuple(tuple(float(v) for v in r) for r in C))

    @property
    def covariance(self) -> FloatArray:
        """The 6 x 6 covariance diag(std) C diag(std)."""
        s = np.asarray(self.std)
        return np.asarray(self.correlation) * np.outer(s, s)

    def noise_factor(self) -> FloatArray:
        """L with L L^T = covariance (symmetric square root: valid for singular covariances)."""
        w, V = np.linalg.eigh(self.covariance)
        return np.asarray(V * np.sqrt(np.clip(w, 0.0, None)), dtype=float)


def fit_noise_profile(
    readings: Sequence[PoseMeasurement], *, X_CT_true: FloatArray | None = None
) -> PoseNoiseProfile:
    """Fit a :class:`PoseNoiseProfile` to readings of a static tag.

    With ``X_CT_true`` the errors are taken against it (bias = mean error); without it, against
    the readings' own mean pose (bias 0: a spread only). ``dropout_prob`` is the fraction of
    invalid readings. Needs at least 3 valid readings.
    """
    valid = [r for r in readings if r.valid]
    if len(valid) < 3:
        raise ConfigError(f"fit_noise_profile needs >= 3 valid readings, got {len(valid)}")
    if X_CT_true is None:
        rots = Rotation.from_quat(np.array([r.quat_AB for r in valid]), scalar_first=True)
        X_ref = np.eye(4)
        X_ref[:3, :3] = rots.mean().as_matrix()
        X_ref[:3, 3] = np.mean([r.p_AB for r in valid], axis=0)
    else:
        X_ref = np.asarray(X_CT_true, dtype=float)
    E = np.array([pose_error_C(r, X_ref) for r in valid])  # (n, 6)
    std = E.std(axis=0, ddof=1)
    cov = np.cov(E, rowvar=False)
    s = np.where(std > 0.0, std, 1.0)
    corr = cov / np.outer(s, s)
    corr = 0.5 * (corr + corr.T)
    np.fill_diagonal(corr, 1.0)
    return PoseNoiseProfile(
        bias=tuple(E.mean(axis=0)) if X_CT_true is not None else (0.0,) * 6,
        std=tuple(std),
        correlation=tuple(tuple(r) for r in corr),
        dropout_prob=min(1.0 - 1e-9, 1.0 - len(valid) / len(readings)),
        n_samples=len(valid),
    )


@dataclass(frozen=True, kw_only=True)
class NoisyPoseConfig(TagView):
    """The fast pose sensor: true tag pose + fitted noise, same timing as the camera.

    The :class:`TagView` fields name the camera and the tag; the tag size and the image size
    serve the visibility and field-of-view tests.

    Attributes (beyond :class:`TagView`'s):
        tag_site: the site at the tag frame T (``models.fiducials.add_tag``).
        noise: the noise profile (fit it with :func:`fit_noise_profile`).
        max_view_angle_deg: samples viewing the face more obliquely than this are invalid,
            deg (the detector's limit is similar; ours is a choice).
    """

    tag_site: str
    noise: PoseNoiseProfile = field(default_factory=PoseNoiseProfile)
    max_view_angle_deg: float = 75.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.tag_site:
            raise ConfigError("NoisyPoseConfig.tag_site must be a non-empty name")
        if not (0.0 < self.max_view_angle_deg < 90.0):
            raise ConfigError(
                f"max_view_angle_deg must be in (0, 90), got {self.max_view_angle_deg}"
            )


class NoisyPoseSensor(SampledSensor[NoisyPoseConfig, "FloatArray | None", PoseMeasurement]):
    """True pose of the tag in C plus :class:`PoseNoiseProfile` noise; no rendering.

    Validity: the tag centre and its four corners must project inside the image, every ray from
    the camera to them must first hit the tag's own body (no occluder), the face must be seen at
    most ``max_view_angle_deg`` off its normal, and the sample survives ``dropout_prob``.
    """

    def __init__(self, config: NoisyPoseConfig, model: mujoco.MjModel) -> None:
        self._model = model
        cid = _camera_id(model, config.camera)
        self._site = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, config.tag_site))
        if self._site < 0:
            raise ModelError(f"no site named {config.tag_site!r} in the model (the tag frame)")
        self._body = int(model.site_bodyid[self._site])
        super().__init__(config, model, rate_hz=config.rate_hz, delay_s=config.latency_s)
        self.camera = _pinhole(model, cid, config)
        self._L = config.noise.noise_factor()
        self._bias = np.asarray(config.noise.bias)
        h = 0.5 * config.tag_size_m
        self._probe_T = np.array([[0, 0, 0], [h, h, 0], [-h, h, 0], [-h, -h, 0], [h, -h, 0]])
        self._cos_max = math.cos(math.radians(config.max_view_angle_deg))

    def visible(self, data: mujoco.MjData) -> bool:
        """Whether the camera would see the tag now (field of view, facing, occlusion)."""
        m, cfg = self._model, self.config
        X_CT = tag_pose_in_camera(m, data, camera=cfg.camera, site=cfg.tag_site)
        p_C = self._probe_T @ X_CT[:3, :3].T + X_CT[:3, 3]  # (5, 3)
        if np.any(p_C[:, 2] <= 0.0):
            return False
        uv = p_C[:, :2] / p_C[:, 2:3] * [self.camera.fx, self.camera.fy] + [
            self.camera.cx,
            self.camera.cy,
        ]
        if np.any(uv < 0.0) or np.any(uv > [cfg.width, cfg.height]):
            return False
        view = p_C[0] / np.linalg.norm(p_C[0])
        if -float(X_CT[:3, 2] @ view) < self._cos_max:
            return False
        X_WC = camera_pose_W(m, data, cfg.camera)
        eye = X_WC[:3, 3]
        geomid = np.zeros(1, dtype=np.int32)
        for p in p_C:
            p_W = X_WC[:3, :3] @ (p * 0.999) + eye  # just short of the face, toward the camera
            vec = p_W - eye
            dist = mujoco.mj_ray(m, data, eye, vec, None, 1, -1, geomid)
            if dist >= 0.0 and dist < 0.995 and int(m.geom_bodyid[geomid[0]]) != self._body:
                return False
        return True

    def _invalid(self, t: float) -> PoseMeasurement:
        return _invalid(t, self.config.frame, self.config.reference)

    def _make(self, sample: Sample[FloatArray | None]) -> PoseMeasurement:
        frame, reference = self.config.frame, self.config.reference
        if sample.value is None:
            return _invalid(sample.t, frame, reference)
        v = sample.value
        return PoseMeasurement(
            t=sample.t, p_AB=v[:3].copy(), quat_AB=v[3:].copy(), frame=frame, reference=reference
        )

    def _take(self, data: mujoco.MjData, rng: np.random.Generator) -> FloatArray | None:
        """[p_CT (3,), q_CT (4,)] with noise, or None when the tag is not seen (or dropped)."""
        cfg = self.config
        if not (self.visible(data) and rng.random() >= cfg.noise.dropout_prob):
            return None
        X = tag_pose_in_camera(self._model, data, camera=cfg.camera, site=cfg.tag_site)
        e = self._bias + self._L @ rng.standard_normal(6)
        R = Rotation.from_rotvec(e[3:]).as_matrix() @ X[:3, :3]
        return np.concatenate(
            [X[:3, 3] + e[:3], Rotation.from_matrix(R).as_quat(scalar_first=True)]
        )
