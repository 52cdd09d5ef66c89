"""AprilTag fiducials and a calibrated pinhole camera, built with MjSpec (s2 Sec. II, s3 Sec. IV).

s2 puts a BCH-coded fiducial on the object and computes its 6D pose from the four corner
keypoints with a calibrated monocular camera; s3 uses AprilTags seen by an overhead camera. We
use the AprilTag 36h11 family throughout.

The tag image is generated here as a numpy array from the family's code word. The code words
and their bit layout are those of the AprilTag project (tag36h11, University of Michigan APRIL
Robotics Laboratory, BSD 2-Clause licence). They are read at run time from the AprilTag C library
that ``pupil-apriltags`` ships, so no table is copied into this module and every id 0..586
is available.

Frames (simulator side):

- T, the tag frame (site ``<name>``): origin at the tag centre, z the outward face normal, x to
  the right of the printed tag image (its columns), y up the image (against its rows).
- C, the camera's optical frame: x right in the image, y down, z along the viewing direction
  (OpenCV / ROS ``*_optical_frame``). MuJoCo's own camera frame M looks along -z with y up;
  ``R_MC = diag(1, -1, -1)`` (:data:`R_CAMERA_OPTICAL`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray
from pupil_apriltags import Detector

from inhand.errors import ConfigError, ModelError

__all__ = [
    "R_CAMERA_OPTICAL",
    "TAG36H11_COUNT",
    "PinholeCamera",
    "TagMount",
    "add_camera",
    "add_tag",
    "camera_quat_looking_at",
    "tag36h11_cells",
    "tag36h11_image",
    "tag_detector",
]

FloatArray = NDArray[np.float64]

TAG36H11_COUNT = 587
"""Number of tags in the 36h11 family (ids 0..586)."""

R_CAMERA_OPTICAL: FloatArray = np.diag([1.0, -1.0, -1.0])
"""Rotation R_MC of the optical frame C (z forward, y down) in MuJoCo's camera frame M."""

_TAG_CELLS = 10
"""Cells across a 36h11 tag image: 1 white + 1 black border cell on each side + 6 x 6 data."""
_BLACK_CELLS = 8
"""Cells across the black border square: the edge the detector's ``tag_size`` refers to."""


def tag_detector(**options: object) -> Detector:
    """A ``pupil_apriltags.Detector`` that frees its C resources in a safe order.

    pupil-apriltags 1.0.4's ``Detector.__del__`` destroys the tag families before the detector,
    and destroying the detector then reads the freed families: a use-after-free that corrupts
    the heap, so the process aborts later at an unrelated allocation ("malloc(): mismatching
    next->prev_size", seen here in about one test run in three; reported upstream as
    pupil-labs/apriltags PRs 65 and 76). Use this instead of ``Detector(...)``.

    Args:
        options: ``Detector`` keyword arguments (e.g. ``families``, ``quad_decimate``).
    """
    return _OrderedFreeDetector(**options)


class _OrderedFreeDetector(Detector):
    """Destroys the detector first (it uninitialises its families), then the families."""

    def __del__(self) -> None:
        ptr = getattr(self, "tag_detector_ptr", None)
        if ptr is None:
            return
        self.tag_detector_ptr = None  # nothing left for the base class to free
        self.libc.apriltag_detector_destroy.restype = None
        self.libc.apriltag_detector_destroy(ptr)
        for family, family_ptr in self.tag_families.items():
            destroy = getattr(self.libc, f"{family}_destroy")
            destroy.restype = None
            destroy(family_ptr)


@functools.lru_cache(maxsize=1)
def _tag36h11_family() -> tuple[tuple[int, ...], tuple[int, ...], tuple[int, ...], int, int]:
    """(codes, bit_x, bit_y, width_at_border, total_width) of tag36h11 from the AprilTag lib."""
    detector = tag_detector(families="tag36h11")
    fam = detector.tag_families["tag36h11"].contents
    if int(fam.total_width) != _TAG_CELLS or int(fam.width_at_border) != _BLACK_CELLS:
        raise ModelError(
            f"unexpected tag36h11 layout: total_width {fam.total_width}, width_at_border "
            f"{fam.width_at_border} (expected {_TAG_CELLS}, {_BLACK_CELLS})"
        )
    nbits = int(fam.nbits)
    codes = tuple(int(fam.codes[i]) for i in range(int(fam.ncodes)))
    bit_x = tuple(int(fam.bit_x[i]) for i in range(nbits))
    bit_y = tuple(int(fam.bit_y[i]) for i in range(nbits))
    return codes, bit_x, bit_y, int(fam.width_at_border), int(fam.total_width)


def _check_tag_id(tag_id: int) -> int:
    if isinstance(tag_id, bool) or not isinstance(tag_id, int | np.integer):
        raise ConfigError(f"tag_id must be an integer in [0, {TAG36H11_COUNT - 1}], got {tag_id!r}")
    if not 0 <= int(tag_id) < TAG36H11_COUNT:
        raise ConfigError(f"tag_id must be in [0, {TAG36H11_COUNT - 1}] (tag36h11), got {tag_id}")
    return int(tag_id)


def tag36h11_cells(tag_id: int) -> NDArray[np.bool_]:
    """The 10 x 10 cells of tag36h11 ``tag_id``: True = white, row 0 at the top of the image.

    Layout: a one-cell white quiet zone, a one-cell black border, and the 36 data bits. Bit i
    (most significant first) of the code word sits at cell (bit_y[i] + 1, bit_x[i] + 1) and is
    white when set.
    """
    codes, bit_x, bit_y, width_at_border, total_width = _tag36h11_family()
    code = codes[_check_tag_id(tag_id)]
    nbits = len(bit_x)
    cells = np.ones((total_width, total_width), dtype=bool)
    off = (total_width - width_at_border) // 2
    cells[off : off + width_at_border, off : off + width_at_border] = False
    for i in range(nbits):
        if (code >> (nbits - 1 - i)) & 1:
            cells[bit_y[i] + off, bit_x[i] + off] = True
    return cells


def tag36h11_image(tag_id: int, *, pixels_per_cell: int = 8) -> NDArray[np.uint8]:
    """Greyscale image (0 black, 255 white) of tag ``tag_id``, ``10 * pixels_per_cell`` square."""
    if not (isinstance(pixels_per_cell, int) and pixels_per_cell >= 1):
        raise ConfigError(f"pixels_per_cell must be an integer >= 1, got {pixels_per_cell!r}")
    cells = tag36h11_cells(tag_id)
    img = np.where(cells, np.uint8(255), np.uint8(0)).astype(np.uint8)
    return np.kron(img, np.ones((pixels_per_cell, pixels_per_cell), dtype=np.uint8))


@dataclass(frozen=True, kw_only=True)
class TagMount:
    """Names of what :func:`add_tag` added.

    Attributes:
        site: site at the tag frame T (centre of the printed face, z outward).
        geom: the thin visual plate that carries the texture.
        tag_id: the tag's id in tag36h11.
        tag_size_m: edge of the black border square, m (the detector's ``tag_size``).
    """

    site: str
    geom: str
    tag_id: int
    tag_size_m: float


def add_tag(
    spec: mujoco.MjSpec,
    body: mujoco.MjsBody,
    *,
    name: str,
    tag_id: int,
    tag_size_m: float,
    pos: ArrayLike = (0.0, 0.0, 0.0),
    quat_wxyz: ArrayLike = (1.0, 0.0, 0.0, 0.0),
    thickness_m: float = 0.0005,
    pixels_per_cell: int = 16,
) -> TagMount:
    """Print tag36h11 ``tag_id`` on a face: a thin non-colliding textured plate plus a site.

    The plate is a box lying on the face: its inner side at ``pos`` (a point on the body's
    surface), outward normal the z axis of ``quat_wxyz`` (both in ``body``'s frame), its printed
    side ``thickness_m`` further out, where the site (the tag frame T) is. The printed
    area is the full tag with its white quiet zone, ``10 / 8 * tag_size_m`` across. A 2-D
    texture on a box is projected along the geom's z axis (MuJoCo's mapping for primitives),
    so the face shows the image once (``texrepeat 1 1``).

    Args:
        spec: the spec that receives the texture and material assets.
        body: the body carrying the tag (e.g. the object).
        name: base name: the site is ``name``, the geom ``name + "_plate"``.
        tag_id: id in [0, 586].
        tag_size_m: edge of the black square, m, > 0.
        pos: centre of the tag on the body's face, m, in the body frame.
        quat_wxyz: orientation of the tag frame T in the body frame.
        thickness_m: plate thickness, m.
        pixels_per_cell: texture pixels per tag cell.
    """
    tag_id = _check_tag_id(tag_id)
    if not (math.isfinite(tag_size_m) and tag_size_m > 0.0):
        raise ConfigError(f"tag_size_m must be finite and > 0 m, got {tag_size_m}")
    if not (math.isfinite(thickness_m) and thickness_m > 0.0):
        raise ConfigError(f"thickness_m must be finite and > 0 m, got {thickness_m}")
    img = tag36h11_image(tag_id, pixels_per_cell=pixels_per_cell)
    rgb = np.repeat(img[:, :, None], 3, axis=2)
    tex = spec.add_texture(
        name=f"{name}_tex",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        width=int(rgb.shape[1]),
        height=int(rgb.shape[0]),
        nchannel=3,
    )
    tex.data = rgb.tobytes()
    mat = spec.add_material(name=f"{name}_mat", texrepeat=[1.0, 1.0], texuniform=False)
    mat.textures[int(mujoco.mjtTextureRole.mjTEXROLE_RGB)] = f"{name}_tex"
    mat.specular = 0.0
    mat.shininess = 0.0
    mat.reflectance = 0.0
    half_print = 0.5 * tag_size_m * _TAG_CELLS / _BLACK_CELLS
    q = np.asarray(quat_wxyz, dtype=float)
    q = q / np.linalg.norm(q)
    p = np.asarray(pos, dtype=float)
    R_BT = _quat_to_matrix(q)
    body.add_geom(
        name=f"{name}_plate",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[half_print, half_print, 0.5 * thickness_m],
        pos=list(p + R_BT[:, 2] * 0.5 * thickness_m),
        quat=list(q),
        material=f"{name}_mat",
        contype=0,
        conaffinity=0,
        mass=0.0,
        group=1,
    )
    body.add_site(
        name=name,
        pos=list(p + R_BT[:, 2] * thickness_m),
        quat=list(q),
        size=[0.002, 0.002, 0.002],
        group=5,
    )
    return TagMount(site=name, geom=f"{name}_plate", tag_id=tag_id, tag_size_m=float(tag_size_m))


@dataclass(frozen=True, kw_only=True)
class PinholeCamera:
    """An ideal pinhole camera as MuJoCo renders it: square pixels, no distortion.

    MuJoCo's ``fovy`` is the vertical field of view, so (pixels, image origin at the top-left
    pixel's corner, u right, v down) fy = (height / 2) / tan(fovy / 2), fx = fy, cx = width / 2,
    cy = height / 2.

    Attributes:
        name: the camera's name in the model.
        fovy_deg: vertical field of view, deg, in (0, 180).
        width: image width, pixels.
        height: image height, pixels.
    """

    name: str
    fovy_deg: float = 45.0
    width: int = 640
    height: int = 480

    def __post_init__(self) -> None:
        if not self.name:
            raise ConfigError("PinholeCamera.name must be a non-empty name")
        if not (math.isfinite(self.fovy_deg) and 0.0 < self.fovy_deg < 180.0):
            raise ConfigError(f"fovy_deg must be in (0, 180) deg, got {self.fovy_deg}")
        for field_name in ("width", "height"):
            v = getattr(self, field_name)
            if isinstance(v, bool) or not isinstance(v, int) or not 16 <= v <= 8192:
                raise ConfigError(f"{field_name} must be an integer in [16, 8192] px, got {v!r}")

    @property
    def fy(self) -> float:
        """Vertical focal length, px."""
        return 0.5 * self.height / math.tan(math.radians(self.fovy_deg) / 2.0)

    @property
    def fx(self) -> float:
        """Horizontal focal length, px (= fy: square pixels)."""
        return self.fy

    @property
    def cx(self) -> float:
        """Principal point, px from the image's left edge."""
        return 0.5 * self.width

    @property
    def cy(self) -> float:
        """Principal point, px from the image's top edge."""
        return 0.5 * self.height

    @property
    def intrinsics(self) -> tuple[float, float, float, float]:
        """(fx, fy, cx, cy), px: the ``camera_params`` of an AprilTag detector."""
        return (self.fx, self.fy, self.cx, self.cy)

    @property
    def K(self) -> FloatArray:
        """The 3 x 3 camera matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


def camera_quat_looking_at(
    eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)
) -> FloatArray:
    """Orientation (wxyz, in the parent frame) of a MuJoCo camera at ``eye`` viewing ``target``.

    MuJoCo cameras look along their -z with y up; ``up`` fixes the roll (it must not be
    parallel to the viewing direction).
    """
    e, t, u = (np.asarray(v, dtype=float) for v in (eye, target, up))
    back = e - t
    n = float(np.linalg.norm(back))
    if not n > 0.0:
        raise ConfigError(f"camera eye {e.tolist()} and target {t.tolist()} coincide")
    z = back / n
    x = np.cross(u, z)
    if float(np.linalg.norm(x)) < 1e-9:
        raise ConfigError(f"up {u.tolist()} is parallel to the viewing direction {(-z).tolist()}")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.column_stack([x, y, z]).reshape(-1))
    return q


def add_camera(
    spec: mujoco.MjSpec,
    body: mujoco.MjsBody,
    camera: PinholeCamera,
    *,
    pos: ArrayLike,
    quat_wxyz: ArrayLike,
) -> None:
    """Add ``camera`` to ``body`` at pose (pos m, quat wxyz of MuJoCo's camera frame M).

    Also raises the offscreen buffer to at least the camera's resolution.
    """
    body.add_camera(
        name=camera.name,
        pos=[float(v) for v in np.asarray(pos, dtype=float)],
        quat=[float(v) for v in np.asarray(quat_wxyz, dtype=float)],
        fovy=float(camera.fovy_deg),
        resolution=[float(camera.width), float(camera.height)],
    )
    g = spec.visual.global_
    g.offwidth = max(int(g.offwidth), camera.width)
    g.offheight = max(int(g.offheight), camera.height)


def _quat_to_matrix(q_wxyz: FloatArray) -> FloatArray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(q_wxyz, dtype=float))
    return R.reshape(3, 3)
