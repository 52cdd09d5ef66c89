"""Configuration of the haptic experiments of paper s5: ``haptic-rolling`` and ``haptic-dual``."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal, get_args

from inhand.errors import ConfigError
from inhand.models.arms.planar_dual_arm import DUAL_ARM_PHYSICS, DualArmConfig
from inhand.models.scene import PhysicsOptions

__all__ = ["NOISE_MODES", "HapticConfig", "MocapConfig", "Mode", "NoiseMode", "noise_assignment"]

Mode = Literal["rolling", "dual"]
NoiseMode = Literal["paper", "paper-hand1", "paper-hand2", "x10"]
NOISE_MODES: tuple[str, ...] = get_args(NoiseMode)


def noise_assignment(noise: str) -> tuple[tuple[int, float], tuple[int, float]]:
    """Per arm, (which paper sensor's covariance, Eq. A7 = 1 / A8 = 2; noise std scale).

    paper: hand 1 (A7) on arm 1 and hand 2 (A8) on arm 2; paper-hand1 / paper-hand2: that
    sensor on both arms; x10: as paper with every std times 10.
    """
    table: dict[str, tuple[tuple[int, float], tuple[int, float]]] = {
        "paper": ((1, 1.0), (2, 1.0)),
        "paper-hand1": ((1, 1.0), (1, 1.0)),
        "paper-hand2": ((2, 1.0), (2, 1.0)),
        "x10": ((1, 10.0), (2, 10.0)),
    }
    if noise not in table:
        raise ConfigError(f"noise {noise!r} unknown; use one of {', '.join(NOISE_MODES)}")
    return table[noise]


@dataclass(frozen=True, kw_only=True)
class MocapConfig:
    """The start pose source: s5 Sec. 5's motion capture (PTI Phoenix Visualeyez, LEDs on the
    object), simulated as :class:`~inhand.sensors.fiducial_camera.NoisyPoseSensor` looking down
    on the plane at a marker frame on the object's top face.

    s5 calls the system "highly accurate" and gives no figure. PTI's own accuracy page states
    its 3D volume accuracy as the root sum of the per-axis 1D accuracies, with the example
    0.32 mm (x), 0.32 mm (y), 0.48 mm (z, depth) = 0.66 mm, matching the Visualeyez's published
    nominal 0.65 +- 0.05 mm RMS (0.6-2.2 m from the tracker): those are the defaults here.

    Attributes:
        position_std_m: std of the marker frame's position across the tracker's view (the
            plane's x and y), m: one marker's 1D accuracy, not divided by the number of
            markers (a motion-capture accuracy is mostly calibration error, shared by nearby
            markers).
        depth_std_m: std along the tracker's view axis (normal to the plane), m.
        yaw_std_deg: std of the heading about the plane's normal, deg. Default: two markers
            140 mm apart on the 160 mm side, each 0.32 mm off independently (the shared part
            moves the body without turning it): sqrt(2) 0.32 mm / 140 mm = 3.2 mrad. Also used
            for the two tilts (which the planar tracker does not use).
        rate_hz: sample rate, Hz (the tracker samples each LED in turn at up to 3300 points/s).
        latency_s: delivery latency, s (PTI: < 0.6 ms; one physics step here).
        height_m: distance of the tracker above the plane, m (PTI states its resolution at
            1.2 m, inside its 0.6-2.2 m accuracy volume).
        fovy_deg: field of view used for the visibility test, deg.
        marker_size_m: edge of the marker plate drawn on the object's top face, m (visual and
            visibility test only).
    """

    position_std_m: float = 0.32e-3
    depth_std_m: float = 0.48e-3
    yaw_std_deg: float = math.degrees(math.sqrt(2.0) * 0.32e-3 / 0.14)
    rate_hz: float = 100.0
    latency_s: float = 0.001
    height_m: float = 1.2
    fovy_deg: float = 60.0
    marker_size_m: float = 0.05

    def __post_init__(self) -> None:
        for name in ("position_std_m", "depth_std_m", "yaw_std_deg", "latency_s"):
            _check(name, getattr(self, name), lambda v: v >= 0, ">= 0")
        for name in ("rate_hz", "height_m", "marker_size_m"):
            _check(name, getattr(self, name), lambda v: v > 0, "> 0")
        _check("fovy_deg", self.fovy_deg, lambda v: 0 < v < 180, "in (0, 180)")


def _check(name: str, v: object, ok: Callable[[float], bool], allowed: str) -> None:
    if not (isinstance(v, (int, float)) and math.isfinite(v) and ok(float(v))):
        raise ConfigError(f"{name} must be finite and {allowed}, got {v!r}")


_POSITIVE = (
    "shove_duration_s",
    "control_dt",
    "squeeze_n",
    "object_width_m",
    "object_length_m",
    "object_mass_kg",
    "object_friction",
    "open_gap_m",
    "close_s",
    "settle_s",
    "roll_s",
    "leg_s",
    "contact_force_n",
    "init_window_s",
)
_NONNEGATIVE = (
    "shove_n",
    "table_friction",
    "slip_std_m",
    "normal_std_m",
    "floor_angle_std_deg",
    "shear_mm",
)


@dataclass(frozen=True, kw_only=True)
class HapticConfig:
    """One haptic tracking trial (both experiments share it; ``mode`` picks the script).

    Scripts (pair frame G: midpoint of the hand centres, x from hand 1 to hand 2):
    rolling: hands open -> close and squeeze -> G rotates about hand 1's centre by
    +roll_deg, -roll_deg, 0 (so the object rolls on hand 1 while hand 1 barely moves) -> open.
    dual: close and squeeze -> settle (t0) -> translate, rotate and shear the pair (the
    "teleoperated demonstration" of s5 Sec. 5) -> hold.

    Attributes:
        mode: "rolling" (s5 Sec. 2.2, Fig. 2) or "dual" (Sec. 5, Fig. 7).
        seed: seed of the sensor noise (the only random draw).
        noise: wrench noise: see :func:`noise_assignment`.
        slip_at_s: time of an injected slip (a tangential shove on the object), s since the
            trial's start; None: no slip.
        shove_n: force of the shove along the object's y axis (its sides' direction), N.
        shove_duration_s: how long the shove lasts, s.
        control_dt: control and tracking period, s (a multiple of the physics step).
        squeeze_n: squeeze force of each hand, N (FACTS: 3 N in the prototype).
        object_width_m: distance between the two sides the hands touch (a1a2, a3a4), m.
        object_length_m: length of those sides, m.
        object_mass_kg: object mass, kg.
        object_friction: object sliding friction (the hands' rubber wins the contact).
        table_friction: object-table Coulomb coefficient (low).
        object_pose_W: object pose [x m, y m, theta rad] at the start, plane frame.
        open_gap_m: gap between each hand and the object when open, m.
        close_s: time to close and build up the squeeze, s.
        settle_s: time held still after closing, before t0, s.
        roll_deg: rolling: rotation of the pair about hand 1, deg (the object turns about
            1.5x this relative to hand 1).
        roll_s: rolling: time of each rolling leg, s.
        translate_mm: dual: translation of the pair (x, y), mm.
        rotate_deg: dual: rotation of the pair about its midpoint, deg.
        shear_mm: dual: shear of the pair (hand 1 along +y_G, hand 2 along -y_G), mm.
        leg_s: dual: time of each leg of the demonstration, s.
        contact_force_n: force norm below which a hand's wrench gives no contact, N.
        init_window_s: alpha_h0 (Algorithm 1) comes from the mean wrench over this window
            ending at t0, while the grasp is still (one sample would bias the whole track by
            its noise: ~0.5 deg with hand 2's sensor), s.
        slip_std_m: contact model error of each hand along its contact tangent (the object
            side: creep of the soft contact since t0), std, m. Measured, not tuned: the RMS of
            Algorithm 1's position error on the true contact angles, along the tangent, pooled
            over both hands and seeds 10-12 of a *different* scripted motion than the default
            (translation 12 x 22 mm, rotation 7 deg, shear 10 mm, legs of 1 s;
            ``contact_model_residuals``), so the default run is a hold-out check.
        normal_std_m: the same along the contact normal (penetration changes), m.
        floor_angle_std_deg: orientation model error of each hand, std, deg: the measured
            excess of the orientation error over its predicted std on that calibration motion.
        joint_fusion: fuse the hands' whole 3x3 pose covariances (beyond the paper) instead of
            position and orientation apart as s5 does (see ``fuse_hand_estimates``).
        compensate_inertia: the F/T sensors remove the hands' own inertia (FACTS s5: else ~0.1
            mm / 0.3 deg of error).
        mocap: the start pose measurement's source (s5 Sec. 5: motion capture at t0).
        robot: the robot's numbers.
        physics: MuJoCo options.
    """

    mode: Mode = "dual"
    seed: int = 0
    noise: NoiseMode = "paper"
    slip_at_s: float | None = None
    shove_n: float = 12.0
    shove_duration_s: float = 0.05
    control_dt: float = 0.005
    squeeze_n: float = 3.0
    object_width_m: float = 0.08
    object_length_m: float = 0.16
    object_mass_kg: float = 0.2
    object_friction: float = 1.0
    table_friction: float = 0.02
    object_pose_W: tuple[float, float, float] = (0.0, 0.35, 0.0)
    open_gap_m: float = 0.02
    close_s: float = 0.6
    settle_s: float = 0.4
    roll_deg: float = 15.0
    roll_s: float = 1.0
    translate_mm: tuple[float, float] = (20.0, 30.0)
    rotate_deg: float = 10.0
    shear_mm: float = 15.0
    leg_s: float = 0.8
    contact_force_n: float = 1.0
    init_window_s: float = 0.2
    slip_std_m: float = 1.33e-5
    normal_std_m: float = 3.0e-6
    floor_angle_std_deg: float = 0.048
    joint_fusion: bool = False
    compensate_inertia: bool = True
    mocap: MocapConfig = field(default_factory=MocapConfig)
    robot: DualArmConfig = field(default_factory=DualArmConfig)
    physics: PhysicsOptions = DUAL_ARM_PHYSICS

    def __post_init__(self) -> None:
        if self.mode not in get_args(Mode):
            raise ConfigError(f"mode {self.mode!r} unknown; use 'rolling' or 'dual'")
        noise_assignment(self.noise)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"seed must be an integer >= 0, got {self.seed!r}")
        for name in _POSITIVE:
            _check(name, getattr(self, name), lambda v: v > 0, "> 0")
        for name in _NONNEGATIVE:
            _check(name, getattr(self, name), lambda v: v >= 0, ">= 0")
        self._check_times()
        self._check_motion()

    def _check_times(self) -> None:
        if self.slip_at_s is not None and not (
            math.isfinite(self.slip_at_s) and 0 < self.slip_at_s < self.duration_s
        ):
            raise ConfigError(
                f"slip time {self.slip_at_s!r} s must lie inside the trial, (0, "
                f"{self.duration_s:g}) s"
            )
        if self.init_window_s >= self.settle_s:
            raise ConfigError(
                f"init_window_s {self.init_window_s} s must be shorter than settle_s "
                f"{self.settle_s} s (the grasp must be still while it is averaged)"
            )
        n = self.control_dt / self.physics.timestep
        if abs(n - round(n)) > 1e-9 or round(n) < 1:
            raise ConfigError(
                f"control_dt {self.control_dt} s must be a multiple of the physics step "
                f"{self.physics.timestep} s"
            )

    def _check_motion(self) -> None:
        if not (math.isfinite(self.roll_deg) and 0 < abs(self.roll_deg) <= 40):
            raise ConfigError(f"roll_deg must be in (0, 40] in magnitude, got {self.roll_deg}")
        if not (math.isfinite(self.rotate_deg) and abs(self.rotate_deg) <= 40):
            raise ConfigError(f"rotate_deg must be at most 40 in magnitude, got {self.rotate_deg}")
        if len(self.translate_mm) != 2 or not all(
            math.isfinite(v) and abs(v) <= 60 for v in self.translate_mm
        ):
            raise ConfigError(
                f"translate_mm must be two numbers within +-60 mm, got {self.translate_mm}"
            )
        if len(self.object_pose_W) != 3 or not all(math.isfinite(v) for v in self.object_pose_W):
            raise ConfigError(f"object_pose_W must be 3 finite numbers, got {self.object_pose_W}")

    @property
    def experiment(self) -> str:
        """The registry name of this trial's experiment."""
        return f"haptic-{self.mode}"

    @property
    def t0_s(self) -> float:
        """Time the tracking starts from (the grasp has settled), s."""
        return self.close_s + self.settle_s

    @property
    def duration_s(self) -> float:
        """Length of the whole script, s."""
        if self.mode == "rolling":
            return self.t0_s + 3 * self.roll_s + self.close_s + 0.3
        return self.t0_s + 5 * self.leg_s + 0.3
