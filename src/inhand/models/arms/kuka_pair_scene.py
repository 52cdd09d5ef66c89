"""The scene of paper s2 (Sec. IV, Fig. 7): the KUKA pair, a pedestal, a tagged object, a camera.

The object starts on a slim pedestal midway between the arms, its centre at the pads' open
height (:data:`~inhand.models.arms.kuka_pair.OPEN_HEIGHT_M`), its x axis along the squeeze axis
(the line between the pads). An AprilTag 36h11 lies on its top face (tag frame: the object's
axes, origin on the face centre); a camera looks straight down at it from ``camera_height_m``
above the object. The pedestal is narrower than the object, so the pads grasp the object's
sides above it, and it stays put when the object is lifted.

Physics (:data:`KUKA_PAIR_PHYSICS`): 2 ms steps (four per 125 Hz control tick), implicitfast,
elliptic cones, impratio 10, 5 noslip iterations: the settings under which a flat-pad grasp
creeps 0.03 mm in 5 s (FACTS s2; pyramidal cones without noslip crept 4 mm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from inhand.checks import check_fields
from inhand.errors import ConfigError
from inhand.models.arms.kuka_pair import OPEN_HEIGHT_M, PadFoam, build_kuka_pair
from inhand.models.fiducials import PinholeCamera, TagMount, add_camera, add_tag
from inhand.models.objects import ObjectSpec, add_object
from inhand.models.scene import OBJECT_BODY, PhysicsOptions

__all__ = [
    "CAMERA_NAME",
    "KUKA_PAIR_PHYSICS",
    "OBJECT_BODY",
    "OBJECT_GEOM",
    "PEDESTAL_GEOM",
    "TAG_SITE",
    "KukaPairScene",
    "build_kuka_pair_scene",
    "object_top_m",
]

CAMERA_NAME = "overhead"
TAG_SITE = "object_tag"
OBJECT_GEOM = f"{OBJECT_BODY}_geom"
PEDESTAL_GEOM = "pedestal"

KUKA_PAIR_PHYSICS = PhysicsOptions(timestep=0.002, impratio=10.0, noslip_iterations=5)
"""2 ms, implicitfast, elliptic cones, impratio 10, 5 noslip iterations (module docstring)."""


def object_top_m(obj: ObjectSpec) -> float:
    """Height of the object's top face above its origin, m (boxes, cylinders: axis along z).

    Raises:
        ConfigError: a shape without a flat top face for the tag.
    """
    match obj.shape:
        case "box":
            return float(obj.size[2])
        case "cylinder":
            return float(obj.size[1])
    raise ConfigError(
        f"the s2 scene tags a flat top face: objects are boxes or cylinders, got {obj.shape!r}"
    )


@dataclass(frozen=True, kw_only=True)
class KukaPairScene:
    """Where the scene puts things (all in the robot base frame B = the world).

    Attributes:
        object_pos_B: initial object centre, m; default midway between the arms at the pads'
            open height.
        tag_size_m: edge of the tag's black square, m (it must fit the object's top face).
        camera_height_m: camera height above the object's top face, m.
        camera: the camera's image and field of view.
        pedestal_half_width_m: half-width of the square pedestal top, m (narrower than the
            object, so the pads clear it).
        foam: the pads' foam compliance (:class:`~inhand.models.arms.kuka_pair.PadFoam`);
            None: rigid pads.
    """

    object_pos_B: tuple[float, float, float] = (0.0, 0.0, OPEN_HEIGHT_M)
    tag_size_m: float = 0.04
    camera_height_m: float = 0.6
    camera: PinholeCamera = field(
        default_factory=lambda: PinholeCamera(name=CAMERA_NAME, fovy_deg=45.0)
    )
    pedestal_half_width_m: float = 0.02
    foam: PadFoam | None = field(default_factory=PadFoam)

    def __post_init__(self) -> None:
        check_fields(self, positive=("tag_size_m", "camera_height_m", "pedestal_half_width_m"))
        p = self.object_pos_B
        if len(p) != 3 or not all(math.isfinite(v) for v in p) or p[2] <= 0.1:
            raise ConfigError(f"object_pos_B must be 3 finite numbers with z > 0.1 m, got {p!r}")
        if self.camera.name != CAMERA_NAME:
            raise ConfigError(f"the scene's camera is named {CAMERA_NAME!r}, got {self.camera!r}")


def build_kuka_pair_scene(
    obj: ObjectSpec,
    *,
    scene: KukaPairScene | None = None,
    physics: PhysicsOptions = KUKA_PAIR_PHYSICS,
) -> tuple[mujoco.MjSpec, TagMount]:
    """The robot, floor, pedestal, object with its tag and the overhead camera, ready to compile.

    Raises:
        ConfigError: an object without a flat top face, or one whose top face cannot carry the
            tag (its printed area, 1.25 x the tag, must fit inside the face).
    """
    s = scene or KukaPairScene()
    top = object_top_m(obj)
    half_face = min(obj.size[:2]) if obj.shape == "box" else obj.size[0] / math.sqrt(2.0)
    if 0.5 * s.tag_size_m * 10 / 8 > half_face:
        raise ConfigError(
            f"tag of {s.tag_size_m} m does not fit the top of {obj.name!r} "
            f"(half-face {half_face:.4f} m); choose a smaller tag_size_m"
        )
    half_width = min(obj.size[:2]) if obj.shape == "box" else obj.size[0]
    if s.pedestal_half_width_m >= half_width:
        raise ConfigError(
            f"pedestal half-width {s.pedestal_half_width_m} m must be below the object's "
            "half-width, or the pads would hit it"
        )
    spec = build_kuka_pair(s.foam)
    physics.apply(spec)
    x, y, z = s.object_pos_B
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2.0, 2.0, 0.01],
        rgba=[0.8, 0.8, 0.78, 1.0],
    )  # fmt: skip
    pedestal_top = z - top
    w = s.pedestal_half_width_m
    spec.worldbody.add_geom(
        name=PEDESTAL_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[w, w, 0.5 * pedestal_top],
        pos=[x, y, 0.5 * pedestal_top],
        rgba=[0.4, 0.4, 0.45, 1.0],
    )
    body = add_object(spec, obj, pos_W=(x, y, z + 1e-4))
    tag = add_tag(spec, body, name=TAG_SITE, tag_id=0, tag_size_m=s.tag_size_m, pos=(0, 0, top))
    eye = np.array([x, y, z + top + s.camera_height_m])
    # MuJoCo cameras look along their -z: the identity looks straight down, image x along the
    # world's x (the optical frame: x, -y, -z of the world)
    add_camera(spec, spec.worldbody, s.camera, pos=eye, quat_wxyz=(1.0, 0.0, 0.0, 0.0))
    spec.worldbody.add_light(pos=[x, y + 0.3, z + 1.5], dir=[0.0, -0.2, -1.0])
    return spec, tag
