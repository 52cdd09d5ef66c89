"""Settings of the s3 trials: which task, object, palm orientation, path and controller.

s3 Sec. III.B runs three experiments: a square of the fingertips (the yarn, Fig. 4), an empty
and a water-filled cup moved through two and three waypoints (Fig. 5), and a raw egg whose tag
writes "RAL" (Fig. 6). Each of ours runs the method and then the paper's baseline (a fixed
squeeze, no force planning) on the same object and seed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Literal

from inhand.checks import check_fields
from inhand.control.rigidity_config import PAPER_K_MM_PER_N, RigidityConfig
from inhand.errors import ConfigError
from inhand.models.objects import ObjectSpec, get_object

__all__ = ["PALMS", "TASKS", "RigidityRunConfig"]

TASKS = ("yarn", "cup", "egg")
PALMS = ("up", "side", "down")

_CRUSH_MARGIN = 0.5
"""The controller may plan up to half the crush force per contact (ours)."""


@dataclass(frozen=True, kw_only=True)
class RigidityRunConfig:
    """One s3 trial (and its baseline).

    Attributes:
        task: ``"yarn"`` (a square of the fingertips in free space: s3's yarn carries no
            load; the scene's object is then a marker nothing touches), ``"cup"`` or ``"egg"``.
        fill: the cup's content, ``"empty"`` or ``"water"`` (s3: 0.008 / 0.058 kg).
        waypoints: the cup's waypoints, 2 or 3 (s3 Fig. 5: 2 empty, 3 with water).
        palm: the hand's orientation, ``"up"``, ``"side"`` or ``"down"`` (issue 10 part 8).
        seed: sensor noise.
        robot: the registered hand (default the LEAP-like hand).
        speed_mm_s: the path reference's speed, mm/s.
        dwell_s: the reference rests this long at each waypoint, s (s3 moves waypoint to
            waypoint, 2.79-6.89 s apart).
        letter_height_mm: the height of the egg's letters, mm (width 2.27 x). s3 gives no
            size; 10 mm keeps the tag within +-11 mm of where the hand took it, inside the
            LEAP-like hand's reach with the egg (ours).
        square_mm: the yarn square's side, mm (centred on the fingertips' shape).
        cup_step_mm: the cup's waypoint spacing, mm.
        squeeze_n: the rigidity squeeze per contact, N; None: 1 N for the egg, 0.5 N for the
            cups (a third of their 1.5 N crush force; ours).
        k_mode: ``"identified"`` (press test) or ``"paper"`` (the paper's k for the object).
        baseline: also run the baseline on the same object and seed.
        grasp_timeout_s: time allowed to close, press and settle, s.
        release_s: the hand alone holds the object this long before the path starts, s.
        tail_s: time after the reference reaches the path's end, s.
        camera_rate_hz: the camera's rate, Hz (s3's D405 at 30 Hz).
        center_B: where the object is held out to the hand, m in its base frame; None: the
            hand's layout's. Default: 12 mm nearer the three fingers than the LEAP layout's
            midpoint, where index and ring can still push the egg 7 mm towards the thumb (at
            the midpoint their targets fell 5 mm out of reach and the egg dropped).
        controller: the controller's settings (its mode is set per run).
    """

    task: Literal["yarn", "cup", "egg"] = "egg"
    fill: Literal["empty", "water"] = "empty"
    waypoints: int = 2
    palm: Literal["up", "side", "down"] = "up"
    seed: int = 0
    robot: str = "leap"
    speed_mm_s: float = 4.0
    dwell_s: float = 0.0
    letter_height_mm: float = 10.0
    square_mm: float = 12.0
    cup_step_mm: float = 10.0
    squeeze_n: float | None = None
    k_mode: Literal["identified", "paper"] = "identified"
    baseline: bool = True
    grasp_timeout_s: float = 15.0
    release_s: float = 1.0
    tail_s: float = 1.5
    camera_rate_hz: float = 30.0
    center_B: tuple[float, float, float] | None = (0.115, 0.0, -0.048)
    controller: RigidityConfig = field(default_factory=RigidityConfig)

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ConfigError(f"task must be one of {TASKS}, got {self.task!r}")
        if self.palm not in PALMS:
            raise ConfigError(f"palm must be one of {PALMS}, got {self.palm!r}")
        if self.fill not in ("empty", "water"):
            raise ConfigError(f"fill must be 'empty' or 'water', got {self.fill!r}")
        if self.waypoints not in (2, 3):
            raise ConfigError(f"waypoints must be 2 or 3, got {self.waypoints!r}")
        if self.k_mode not in ("identified", "paper"):
            raise ConfigError(f"k_mode must be 'identified' or 'paper', got {self.k_mode!r}")
        check_fields(
            self,
            positive=(
                "speed_mm_s",
                "square_mm",
                "letter_height_mm",
                "cup_step_mm",
                "grasp_timeout_s",
                "camera_rate_hz",
            ),
            non_negative=("release_s", "tail_s", "dwell_s"),
        )
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ConfigError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.speed_mm_s > 20.0 or not math.isfinite(self.speed_mm_s):
            raise ConfigError(
                f"speed_mm_s {self.speed_mm_s} too fast for s3's quasi-statics; <= 20"
            )
        if self.squeeze_n is not None and not (
            math.isfinite(self.squeeze_n) and self.squeeze_n > 0
        ):
            raise ConfigError(f"squeeze_n must be None or > 0 N, got {self.squeeze_n!r}")
        obj = self.object()
        if obj.crush_force is not None and self.squeeze() >= _CRUSH_MARGIN * obj.crush_force:
            raise ConfigError(
                f"squeeze_n {self.squeeze()} N is not below half the {obj.name} crush force "
                f"({obj.crush_force} N)"
            )

    @property
    def has_baseline(self) -> bool:
        """Whether the baseline runs too: asked for, and not the yarn (it holds nothing, so the
        paper's fixed squeeze and the method command the same motion)."""
        return self.baseline and self.task != "yarn"

    @property
    def object_name(self) -> str:
        """The catalog object of the task (for the yarn: the egg, as a marker nothing touches)."""
        return f"cup_{self.fill}" if self.task == "cup" else "egg"

    def object(self) -> ObjectSpec:
        """The object (ground truth: never shown to the controller)."""
        return get_object(self.object_name)

    def squeeze(self) -> float:
        """The squeeze per contact in use, N (``squeeze_n`` or the object's default)."""
        if self.squeeze_n is not None:
            return self.squeeze_n
        return 0.5 if self.task == "cup" else 1.0

    def max_force_n(self) -> float:
        """The admissible force per contact given to the controller: half the crush force."""
        crush = self.object().crush_force
        return math.inf if crush is None else _CRUSH_MARGIN * crush

    def controller_for(self, mode: Literal["method", "baseline"]) -> RigidityConfig:
        """The controller's settings for one run: its mode and the object's paper k."""
        return dataclasses.replace(
            self.controller,
            mode=mode,
            k_mode=self.k_mode,
            k_paper_mm_per_n=PAPER_K_MM_PER_N[self.object_name],
        )
