"""Configuration of the ``reorient`` experiment (paper s1 on the simulated Allegro hand)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal, get_args

import numpy as np

from inhand.checks import check_fields
from inhand.control.circular_reorientation import FeedbackMode, ReorientConfig
from inhand.control.grasp_acquisition import GraspConfig
from inhand.errors import ConfigError
from inhand.experiments.hand_world import HandWorldConfig
from inhand.experiments.handover import HandoverConfig
from inhand.experiments.skeleton import check_seed
from inhand.models.hands import allegro
from inhand.runtime.plant_host import Transport, check_transport
from inhand.spatial.rotations import normalize_axis

__all__ = [
    "FINGERTIP_SENSORS",
    "PALMS",
    "PAPER_CASES",
    "FingertipSensor",
    "PalmMount",
    "ReorientExperimentConfig",
    "axis_label",
    "parse_axis",
]

PalmMount = Literal["up", "side", "down"]
"""How the hand is mounted: palm up (s1's photo and the default), sideways or down."""
PALMS: tuple[str, ...] = get_args(PalmMount)
_HAND_MOUNTS = {
    "up": allegro.HandMount.PALM_UP,
    "side": allegro.HandMount.SIDEWAYS,
    "down": allegro.HandMount.PALM_DOWN,
}

FingertipSensor = Literal["force", "tactile"]
"""The fingertip sensing: "force" (3-axis force domes, s1) or "tactile" (taxel domes)."""
FINGERTIP_SENSORS: tuple[str, ...] = get_args(FingertipSensor)

#: The paper's three cases (s1 Sec. III): palm-frame axis and total angle gamma, deg.
PAPER_CASES: dict[str, tuple[tuple[float, float, float], float]] = {
    "x": ((1.0, 0.0, 0.0), 35.0),
    "y": ((0.0, 1.0, 0.0), 15.0),
    "z": ((0.0, 0.0, 1.0), 50.0),
}

#: The s1 trial's hand world: the object held out at the Allegro layout's grasp centre (80 mm in
#: front of the palm), the fingertips at its opening (65 mm beyond it), both set explicitly so the
#: config echo states them.
REORIENT_WORLD = HandWorldConfig(
    center_B=allegro.OPEN_LAYOUT.center_B, opening_m=allegro.OPEN_LAYOUT.opening_m
)

_NAMED_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def parse_axis(text: str) -> tuple[float, float, float]:
    """``x``, ``y``, ``z`` or ``X,Y,Z`` (palm frame) as a unit axis; ConfigError naming it."""
    key = text.strip().lower()
    if key in _NAMED_AXES:
        return _NAMED_AXES[key]
    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != 3:
        raise ConfigError(f"axis {text!r} is not x, y, z or three numbers X,Y,Z")
    try:
        u = normalize_axis(values, name=f"axis {text!r}")
    except ConfigError as exc:
        raise ConfigError(f"{exc}; the axis must be a finite, non-zero 3-vector") from None
    return (float(u[0]), float(u[1]), float(u[2]))


def axis_label(axis: Sequence[float]) -> str:
    """The axis as a person writes it: ``x``, ``-y``, the smallest whole numbers along it
    (``(1, 1, 0)`` for 0.7071, 0.7071, 0) when there are some up to 12, else its unit vector to
    two decimals. Any length names the same axis (``(2, 2, 0)`` reads ``(1, 1, 0)``)."""
    u = normalize_axis(axis, name="axis")
    for name, e in _NAMED_AXES.items():
        for sign, prefix in ((1.0, ""), (-1.0, "-")):
            if np.allclose(u, sign * np.asarray(e), atol=1e-9):
                return prefix + name
    smallest = float(np.min(np.abs(u[np.abs(u) > 1e-9])))
    for k in range(1, 13):
        v = u / smallest * k
        whole = np.round(v)
        if np.max(np.abs(whole)) <= 12 and np.allclose(v, whole, atol=1e-6 * k):
            return "(" + ", ".join(f"{int(w)}" for w in whole) + ")"
    return "(" + ", ".join(f"{float(c) + 0.0:.2f}" for c in u) + ")"


@dataclass(frozen=True, kw_only=True)
class ReorientExperimentConfig:
    """Everything one reorientation trial needs.

    Attributes:
        axis_W: rotation axis u in the palm frame {W}.
        angle_deg: total rotation gamma, deg (0 < |gamma| <= 180).
        point_W: a point c on the axis in {W}, m; None: centroid of the estimated contacts.
        object_name: catalog name, or "random" for a seeded random object.
        seed: seed of every random draw (object, sensor noise).
        rotation_time_limit_s: None: 3x the nominal time at the step rate plus 2 s.
        world: the hand world: grasp centre in {W} (``center_B``: where the object is held
            out), opening, physics, fingertip force sensor noise and rate (OptoForce OMD: up to
            1 kHz; the s1 controller runs at 100 Hz).
        handover: grasp time limit, release, settling and the final hold.
        controller: the s1 controller's parameters; its ``feedback`` (TOUCH, the default, or
            NONE: the paper's orientation loop) and ``control_dt`` are the trial's
            (:attr:`feedback`, :attr:`control_dt`; :meth:`with_feedback` sets the former).
        grasp: grasp acquisition parameters; its ``control_dt`` must be the controller's.
        fingertip_sensor: "force" (default): a 3-axis force sensor per fingertip dome (s1);
            "tactile": a taxel dome of the same shape per fingertip
            (:class:`~inhand.models.hands.allegro.TactileTips`), read as a contact blob.
        tactile_rate_hz: taxel image rate, Hz, with ``fingertip_sensor="tactile"``. At most the
            physics rate; default 250 like the force sensor, so the two differ only in what they
            measure (the controller runs at 100 Hz).
        tactile_shear: with ``fingertip_sensor="tactile"``: True (default) gives every taxel a
            shear channel (a three-axis skin, :mod:`inhand.sensors.taxel_shear`), so the
            fingertip estimate carries friction as the force sensor's does; False: a
            pressure-only array (normal force per taxel only).
        video: write an MP4 (not with ``transport="zenoh"``: the scene is in another process).
        transport: where the plant runs (:func:`~inhand.runtime.plant_host.open_plant_host`):
            "local" (default, this process), "inproc" (behind an in-process plant server and
            RemotePlant) or "zenoh" (a spawned plant process over zenoh on loopback). The
            controllers are the same; the metrics then carry the link's message latency.
        palm: how the hand is mounted: "up" (default), "side" or "down"
            (:attr:`hand_mount`); the controller works in the palm frame either way, gravity
            is what changes.
    """

    axis_W: tuple[float, float, float] = (1.0, 0.0, 0.0)
    angle_deg: float = 35.0
    point_W: tuple[float, float, float] | None = None
    object_name: str = "cube_50"
    seed: int = 0
    rotation_time_limit_s: float | None = None
    world: HandWorldConfig = field(default_factory=lambda: REORIENT_WORLD)
    handover: HandoverConfig = field(default_factory=HandoverConfig)
    controller: ReorientConfig = field(default_factory=ReorientConfig)
    grasp: GraspConfig = field(default_factory=GraspConfig)
    fingertip_sensor: FingertipSensor = "force"
    tactile_rate_hz: float = 250.0
    tactile_shear: bool = True
    video: bool = False
    transport: Transport = "local"
    palm: PalmMount = "up"

    def __post_init__(self) -> None:
        normalize_axis(self.axis_W, name="axis")
        a = self.angle_deg
        if not np.isfinite(a) or a == 0 or abs(a) > 180:
            raise ConfigError(
                f"angle {a} deg not allowed: it must be finite, non-zero and at most 180 in "
                "magnitude"
            )
        if self.point_W is not None and (
            len(self.point_W) != 3 or not np.all(np.isfinite(self.point_W))
        ):
            raise ConfigError(f"point {self.point_W!r} must be three finite numbers X,Y,Z (m)")
        check_seed(self.seed)
        if self.grasp.control_dt != self.controller.control_dt:
            raise ConfigError(
                f"grasp.control_dt {self.grasp.control_dt} s differs from controller.control_dt "
                f"{self.controller.control_dt} s: one trial runs one control period"
            )
        check_fields(
            self,
            positive=("tactile_rate_hz", "rotation_time_limit_s"),
        )
        if not isinstance(self.tactile_shear, bool):
            raise ConfigError(f"tactile_shear must be true or false, got {self.tactile_shear!r}")
        if self.world.center_B is None or self.world.opening_m is None:
            raise ConfigError("world.center_B and world.opening_m must be set for a reorient trial")
        if self.fingertip_sensor not in FINGERTIP_SENSORS:
            raise ConfigError(
                f"fingertip sensor {self.fingertip_sensor!r} unknown; use one of "
                f"{', '.join(FINGERTIP_SENSORS)}"
            )
        check_transport(self.transport)
        if self.palm not in PALMS:
            raise ConfigError(f"palm {self.palm!r} unknown; use one of {', '.join(PALMS)}")
        if self.video and self.transport == "zenoh":
            raise ConfigError(
                "video needs the scene in this process: use transport 'local' or 'inproc', "
                "not 'zenoh'"
            )

    @property
    def grasp_center_W(self) -> tuple[float, float, float]:
        """Where the object is held out to the hand, {W}, m (``world.center_B``)."""
        assert self.world.center_B is not None  # checked in __post_init__
        return self.world.center_B

    @property
    def feedback(self) -> FeedbackMode:
        """What closes the rotation loop (the controller's ``feedback``)."""
        return self.controller.feedback

    @property
    def control_dt(self) -> float:
        """Control period of every phase, s (the controller's and the grasp's)."""
        return self.controller.control_dt

    @property
    def hand_mount(self) -> allegro.HandMount:
        """The hand's mount pose in the world for :attr:`palm`."""
        return _HAND_MOUNTS[self.palm]

    @property
    def rotation_speed_deg_s(self) -> float:
        """The commanded rotation speed, deg/s: the controller's step per tick over the
        control period (s1's 0.05 deg per 10 ms tick is 5 deg/s)."""
        return self.controller.speed.step_deg / self.control_dt

    def with_speed(self, deg_s: float) -> ReorientExperimentConfig:
        """This config rotating at ``deg_s`` deg/s (the step per tick is speed x period)."""
        if not (math.isfinite(deg_s) and deg_s > 0):
            raise ConfigError(f"rotation speed must be a finite number > 0 deg/s, got {deg_s!r}")
        speed = dataclasses.replace(self.controller.speed, step_deg=deg_s * self.control_dt)
        return dataclasses.replace(
            self, controller=dataclasses.replace(self.controller, speed=speed)
        )

    def with_feedback(self, feedback: FeedbackMode) -> ReorientExperimentConfig:
        """This config with the controller's feedback set to ``feedback``."""
        return dataclasses.replace(
            self, controller=dataclasses.replace(self.controller, feedback=feedback)
        )

    @property
    def time_limit_s(self) -> float:
        """Time allowed for the rotation phase, s."""
        if self.rotation_time_limit_s is not None:
            return self.rotation_time_limit_s
        nominal = abs(self.angle_deg) / self.controller.speed.step_deg * self.control_dt
        return 3.0 * nominal + 2.0
