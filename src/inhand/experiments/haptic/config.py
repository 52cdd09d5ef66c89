"""Configuration of the haptic experiments of paper s5: ``haptic-rolling`` and ``haptic-dual``.

One trial's config (:class:`HapticConfig`) holds the loop's own settings (mode, seed, control
period) and one sub-config per concern: the scene (:class:`SceneConfig`), the scripted motion
(:class:`MotionConfig`), the sensors (:class:`~.sensor_config.SensorsConfig`), the tracker's
settings (:class:`EstimatorConfig`) and the disturbance (:class:`DisturbanceConfig`). Each
validates its own fields; :class:`HapticConfig` checks only what spans two of them and never
changes a sub-config's field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, get_args

from inhand.checks import check_fields, check_int
from inhand.errors import ConfigError
from inhand.models.arms.planar_dual_arm import DUAL_ARM_PHYSICS, DualArmConfig
from inhand.models.scene import PhysicsOptions

from .sensor_config import NOISE_MODES, MocapConfig, NoiseMode, SensorsConfig, noise_assignment

__all__ = [
    "FAST_MOTION",
    "NOISE_MODES",
    "DisturbanceConfig",
    "EstimatorConfig",
    "HapticConfig",
    "MocapConfig",
    "Mode",
    "MotionConfig",
    "NoiseMode",
    "SceneConfig",
    "SensorsConfig",
    "noise_assignment",
]

Mode = Literal["rolling", "dual"]


def _finite_tuple(owner: str, name: str, value: tuple[float, ...], n: int, limit: float) -> None:
    if len(value) != n or not all(math.isfinite(v) and abs(v) <= limit for v in value):
        raise ConfigError(
            f"{owner}.{name} must be {n} finite numbers within +-{limit:g}, got {value}"
        )


@dataclass(frozen=True, kw_only=True)
class SceneConfig:
    """The robot, the object and the table (the object's numbers the tracker never sees).

    Attributes:
        object_width_m: distance between the two sides the hands touch (a1a2, a3a4), m.
        object_length_m: length of those sides, m.
        object_mass_kg: object mass, kg.
        object_friction: object sliding friction (the hands' rubber wins the contact).
        table_friction: object-table Coulomb coefficient (low).
        object_pose_W: object pose [x m, y m, theta rad] at the start, plane frame.
        robot: the robot's numbers.
        physics: MuJoCo options.
    """

    object_width_m: float = 0.08
    object_length_m: float = 0.16
    object_mass_kg: float = 0.2
    object_friction: float = 1.0
    table_friction: float = 0.02
    object_pose_W: tuple[float, float, float] = (0.0, 0.35, 0.0)
    robot: DualArmConfig = field(default_factory=DualArmConfig)
    physics: PhysicsOptions = DUAL_ARM_PHYSICS

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=("object_width_m", "object_length_m", "object_mass_kg", "object_friction"),
            non_negative=("table_friction",),
        )
        _finite_tuple("SceneConfig", "object_pose_W", self.object_pose_W, 3, math.inf)
        for name, kind in (("robot", DualArmConfig), ("physics", PhysicsOptions)):
            if not isinstance(getattr(self, name), kind):
                raise ConfigError(f"SceneConfig.{name} must be a {kind.__name__}")


@dataclass(frozen=True, kw_only=True)
class MotionConfig:
    """The scripted pair motion (pair frame G: midpoint of the hand centres, x from hand 1 to
    hand 2).

    rolling: hands open -> close and squeeze -> G rotates about hand 1's centre by +roll_deg,
    -roll_deg, 0 (so the object rolls on hand 1 while hand 1 barely moves) -> open.
    dual: close and squeeze -> settle (t0) -> translate, rotate and shear the pair (the
    "teleoperated demonstration" of s5 Sec. 5) -> hold.

    Attributes:
        squeeze_n: squeeze force of each hand, N (FACTS: 3 N in the prototype).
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
    """

    squeeze_n: float = 3.0
    open_gap_m: float = 0.02
    close_s: float = 0.6
    settle_s: float = 0.4
    roll_deg: float = 15.0
    roll_s: float = 1.0
    translate_mm: tuple[float, float] = (20.0, 30.0)
    rotate_deg: float = 10.0
    shear_mm: float = 15.0
    leg_s: float = 0.8

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=("squeeze_n", "open_gap_m", "close_s", "settle_s", "roll_s", "leg_s"),
            non_negative=("shear_mm",),
        )
        if not (math.isfinite(self.roll_deg) and 0 < abs(self.roll_deg) <= 40):
            raise ConfigError(
                f"MotionConfig.roll_deg must be in (0, 40] in magnitude, got {self.roll_deg}"
            )
        if not (math.isfinite(self.rotate_deg) and abs(self.rotate_deg) <= 40):
            raise ConfigError(
                f"MotionConfig.rotate_deg must be at most 40 in magnitude, got {self.rotate_deg}"
            )
        _finite_tuple("MotionConfig", "translate_mm", self.translate_mm, 2, 60.0)

    @property
    def t0_s(self) -> float:
        """Time the tracking starts from (the grasp has settled), s."""
        return self.close_s + self.settle_s

    def duration_s(self, mode: Mode) -> float:
        """Length of the whole script of ``mode``, s."""
        if mode == "rolling":
            return self.t0_s + 3 * self.roll_s + self.close_s + 0.3
        return self.t0_s + 5 * self.leg_s + 0.3

    def release_s(self, mode: Mode) -> float:
        """Time the script stops holding the object, s: rolling opens the hands after its rolls;
        dual holds it to the end."""
        if mode == "rolling":
            return self.t0_s + 3 * self.roll_s
        return self.duration_s(mode)


@dataclass(frozen=True, kw_only=True)
class EstimatorConfig:
    """The tracker's own settings (s5 Algorithm 1, Eqs. 12-14): what it assumes, not the world.

    Attributes:
        contact_force_n: force norm below which a hand's wrench gives no contact, N.
        init_window_s: alpha_h0 (Algorithm 1) comes from the mean wrench over this window
            ending at t0, while the grasp is still (one sample would bias the whole track by
            its noise: ~0.5 deg with hand 2's sensor), s.
        slip_std_m: contact model error of each hand along its contact tangent (the object
            side: creep of the soft contact since t0), std, m. The RMS of Algorithm 1's
            position error on the true contact angles, along the tangent, pooled over both hands
            and seeds 10-12 of a *different* scripted motion than the default
            (``contact_model_residuals``; docs/haptic.md), so the default run is a hold-out.
        normal_std_m: the same along the contact normal (penetration changes), m.
        floor_angle_std_deg: orientation model error of each hand, std, deg: the measured
            excess of the orientation error over its predicted std on that calibration motion.
        joint_fusion: fuse the hands' whole 3x3 pose covariances (beyond the paper) instead of
            position and orientation apart as s5 does (see ``fuse_hand_estimates``).
    """

    contact_force_n: float = 1.0
    init_window_s: float = 0.2
    slip_std_m: float = 1.33e-5
    normal_std_m: float = 3.0e-6
    floor_angle_std_deg: float = 0.048
    joint_fusion: bool = False

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=("contact_force_n", "init_window_s"),
            non_negative=("slip_std_m", "normal_std_m", "floor_angle_std_deg"),
        )
        if not isinstance(self.joint_fusion, bool):
            raise ConfigError(
                f"EstimatorConfig.joint_fusion must be a bool, got {self.joint_fusion!r}"
            )


@dataclass(frozen=True, kw_only=True)
class DisturbanceConfig:
    """The world's ``--slip-at`` shove on the object (not part of the method).

    The default shove is sized on the grasp it disturbs: 4 N for 50 ms (0.2 N s) along the
    object's sides. The default grasp (3 N squeeze per hand, friction 1.0) holds 2.3-3.7 N along
    them (a force ramped at 20 N/s from 1.5-4.0 s of the script), less than 2 x 3 N because part
    of each hand's friction already balances the couple of the two squeeze forces, which are
    offset along the sides once the object has rolled. 4 N exceeds that at every time of the
    script, so the object slips along the hands (3-30 mm) and is held again; 12 N (3-5 times
    it) threw the object out of the hands (docs/haptic.md).

    Attributes:
        slip_at_s: time of an injected slip (a tangential shove on the object), s since the
            trial's start; None: no slip.
        shove_n: force of the shove along the object's y axis (its sides' direction), N.
        shove_duration_s: how long the shove lasts, s.
    """

    slip_at_s: float | None = None
    shove_n: float = 4.0
    shove_duration_s: float = 0.05

    def __post_init__(self) -> None:
        check_fields(self, positive=("slip_at_s", "shove_duration_s"), non_negative=("shove_n",))


FAST_MOTION = MotionConfig(
    roll_deg=6.0,
    roll_s=0.4,
    translate_mm=(10.0, 15.0),
    rotate_deg=5.0,
    shear_mm=7.5,
    leg_s=0.4,
)
"""A short script for smoke runs (a few seconds of wall time): the default's close and still
grasp, then its moves at the default's speeds, smaller and shorter (rolls 0.4 of the default,
the dual legs half)."""

_PARTS = (
    ("scene", SceneConfig),
    ("motion", MotionConfig),
    ("sensors", SensorsConfig),
    ("estimator", EstimatorConfig),
    ("disturbance", DisturbanceConfig),
)


@dataclass(frozen=True, kw_only=True)
class HapticConfig:
    """One haptic tracking trial (both experiments share it; ``mode`` picks the script).

    Attributes:
        mode: "rolling" (s5 Sec. 2.2, Fig. 2) or "dual" (Sec. 5, Fig. 7).
        seed: seed of the sensor noise (the only random draw).
        control_dt: control and tracking period, s (a multiple of the physics step).
        scene: the robot, object and table.
        motion: the scripted pair motion.
        sensors: the wrist F/T noise and the motion capture.
        estimator: the tracker's settings.
        disturbance: the injected slip, if any.
    """

    mode: Mode = "dual"
    seed: int = 0
    control_dt: float = 0.005
    scene: SceneConfig = field(default_factory=SceneConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    sensors: SensorsConfig = field(default_factory=SensorsConfig)
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)

    def __post_init__(self) -> None:
        if self.mode not in get_args(Mode):
            raise ConfigError(f"HapticConfig.mode {self.mode!r} unknown; use 'rolling' or 'dual'")
        check_int(self, "seed", minimum=0)
        check_fields(self, positive=("control_dt",))
        for name, kind in _PARTS:
            if not isinstance(getattr(self, name), kind):
                raise ConfigError(
                    f"HapticConfig.{name} must be a {kind.__name__}, got {getattr(self, name)!r}"
                )
        self._check_across()

    def _check_across(self) -> None:
        """What spans two sub-configs: the slip inside the script, the averaging window inside
        the still grasp, the control period on the physics step."""
        slip = self.disturbance.slip_at_s
        if slip is not None and not slip < self.duration_s:
            raise ConfigError(
                f"slip time {slip!r} s must lie inside the trial, (0, {self.duration_s:g}) s"
            )
        if self.estimator.init_window_s >= self.motion.settle_s:
            raise ConfigError(
                f"estimator.init_window_s {self.estimator.init_window_s} s must be shorter than "
                f"motion.settle_s {self.motion.settle_s} s (the grasp must be still while it is "
                "averaged)"
            )
        step = self.scene.physics.timestep
        n = self.control_dt / step
        if abs(n - round(n)) > 1e-9 or round(n) < 1:
            raise ConfigError(
                f"control_dt {self.control_dt} s must be a multiple of the physics step {step} s"
            )

    @property
    def experiment(self) -> str:
        """The registry name of this trial's experiment."""
        return f"haptic-{self.mode}"

    @property
    def t0_s(self) -> float:
        """Time the tracking starts from (the grasp has settled), s."""
        return self.motion.t0_s

    @property
    def duration_s(self) -> float:
        """Length of the whole script, s."""
        return self.motion.duration_s(self.mode)
