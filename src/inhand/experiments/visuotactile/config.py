"""Settings of a visuotactile trial (paper s2 Sec. IV): object, phases, targets, disturbances."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from inhand.checks import check_fields
from inhand.control.visuotactile_config import VisuotactileConfig
from inhand.errors import ConfigError
from inhand.models.objects import ObjectSpec, get_object

__all__ = [
    "PHASES",
    "S2_OBJECTS",
    "Phase",
    "S2ObjectRanges",
    "VisuotactileRunConfig",
    "random_s2_object",
    "s2_object",
]

Phase = Literal["grasp", "translate", "rotate-z", "rotate-x", "all"]
PHASES: tuple[str, ...] = ("grasp", "translate", "rotate-z", "rotate-x", "all")

S2_OBJECTS: tuple[str, ...] = ("pad_box_160", "pad_box_120", "pad_cylinder_120")
"""The catalog objects sized for the 8 x 8 cm pads (:data:`inhand.models.objects.CATALOG`);
``pad_box_160`` (16 x 6 x 6 cm, 0.2 kg, friction 1, FACTS's s2 prototype) is the default. Any
catalog box or upright cylinder is accepted; the scene checks it has a top face for the tag."""


@dataclass(frozen=True, kw_only=True)
class S2ObjectRanges:
    """Ranges of :func:`random_s2_object` (our choice, within the pads' and arms' reach).

    Attributes:
        width_m: full width across the squeeze (object x), m.
        depth_m: full size along y and z (box) or the height (cylinder), m.
        mass_kg: mass, kg.
        friction: sliding friction coefficient.
    """

    width_m: tuple[float, float] = (0.10, 0.18)
    depth_m: tuple[float, float] = (0.055, 0.075)
    mass_kg: tuple[float, float] = (0.1, 0.3)
    friction: tuple[float, float] = (0.7, 1.2)


def random_s2_object(rng: np.random.Generator, ranges: S2ObjectRanges | None = None) -> ObjectSpec:
    """A seeded box or upright cylinder within ``ranges`` (each quantity its own draw)."""
    r = ranges or S2ObjectRanges()
    shape: Literal["box", "cylinder"] = "box" if rng.random() < 0.5 else "cylinder"
    w = float(rng.uniform(*r.width_m))
    h = float(rng.uniform(*r.depth_m))
    mass, mu = float(rng.uniform(*r.mass_kg)), float(rng.uniform(*r.friction))
    size = (0.5 * w, 0.5 * h, 0.5 * h) if shape == "box" else (0.5 * w, 0.5 * h)
    return ObjectSpec(name=f"random_{shape}", shape=shape, size=size, mass=mass, friction=mu)


def s2_object(name: str, seed: int) -> ObjectSpec:
    """A catalog box or cylinder, or ``"random"``: the seed's random object."""
    if name == "random":
        return random_s2_object(np.random.default_rng([seed, 9]))
    obj = get_object(name)  # names the catalog when unknown
    if obj.shape not in ("box", "cylinder"):
        raise ConfigError(
            f"object {name!r} is a {obj.shape}: the s2 scene tags a flat top face, use a box or "
            f"cylinder (e.g. {', '.join(S2_OBJECTS)})"
        )
    return obj


@dataclass(frozen=True, kw_only=True)
class VisuotactileRunConfig:
    """One trial.

    Attributes:
        phase: which part of s2 Sec. IV runs after the grasp: ``translate`` (10 cm along z,
            x, y in sequence), ``rotate-z`` / ``rotate-x`` (lift 10 cm, then turn), ``grasp``
            (grasp and hold) or ``all`` (translate, then return and both rotations).
        object_name: catalog name or ``random``.
        seed: seeds sensor noise and the random object.
        target_s: time per target, s (s2 Fig. 8 sets a new one every 13-17 s; ours is shorter).
        hold_s: hold after the grasp before the first target, s.
        grasp_timeout_s: the grasp must hold within this, s.
        move_m: each translation, m (s2: 10 cm).
        rotate_z_deg, rotate_x_deg: the rotations, deg (the issue: 30 and 25).
        push_n: a push on the object mid-hold of the first target, N (None: none), along the
            object's y for ``push_s``.
        push_s: push duration, s.
        vision_loss_s: camera blind for this long during the first rotation, s (None: never).
        camera_rate_hz: the marker camera's frame rate, Hz (s2 Sec. IV: 30).
        tactile_rate_hz: the pads' image rate, Hz (s2 Sec. IV: limited to the camera's 30).
        video: also render an MP4 of the trial (offscreen).
        controller: the controller's settings (its filter windows: ``pose.window``,
            ``tactile.window``, 20 frames each as s2 Sec. IV).
    """

    phase: Phase = "translate"
    object_name: str = "pad_box_160"
    seed: int = 0
    target_s: float = 6.0
    hold_s: float = 1.0
    grasp_timeout_s: float = 10.0
    move_m: float = 0.10
    rotate_z_deg: float = 30.0
    rotate_x_deg: float = 25.0
    push_n: float | None = None
    push_s: float = 0.1
    vision_loss_s: float | None = None
    camera_rate_hz: float = 30.0
    tactile_rate_hz: float = 30.0
    video: bool = False
    controller: VisuotactileConfig = field(default_factory=VisuotactileConfig)

    def __post_init__(self) -> None:
        if self.phase not in PHASES:
            raise ConfigError(f"phase {self.phase!r} unknown; use one of {', '.join(PHASES)}")
        check_fields(
            self,
            positive=(
                "target_s",
                "hold_s",
                "grasp_timeout_s",
                "move_m",
                "push_s",
                "camera_rate_hz",
                "tactile_rate_hz",
            ),
            non_negative=("push_n", "vision_loss_s"),
            finite=("rotate_z_deg", "rotate_x_deg"),
        )
        if abs(self.rotate_z_deg) > 60 or abs(self.rotate_x_deg) > 60:
            raise ConfigError("rotations are limited to 60 deg (the arms' wrist range)")
        s2_object(self.object_name, self.seed)  # checks the name
        physics_hz = 500.0  # the scene's 2 ms step
        for name in ("camera_rate_hz", "tactile_rate_hz"):
            if getattr(self, name) > physics_hz:
                raise ConfigError(
                    f"{name} {getattr(self, name)} Hz exceeds the physics rate 500 Hz"
                )
        if self.vision_loss_s is not None and self.phase in ("grasp", "translate"):
            raise ConfigError(
                f"vision_loss_s acts during a rotation: phase {self.phase!r} has none "
                "(use rotate-z, rotate-x or all)"
            )
        if self.vision_loss_s is not None and self.vision_loss_s >= self.target_s:
            raise ConfigError(
                f"vision_loss_s {self.vision_loss_s} s must be shorter than a target "
                f"({self.target_s} s)"
            )

    @property
    def rotate_z_rad(self) -> float:
        """The z rotation, rad."""
        return math.radians(self.rotate_z_deg)

    @property
    def rotate_x_rad(self) -> float:
        """The x rotation, rad."""
        return math.radians(self.rotate_x_deg)
