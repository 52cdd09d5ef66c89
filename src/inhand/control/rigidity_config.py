"""Settings and tasks of the graph-rigidity controller (paper s3, Secs. II-III).

Gains are continuous-time (per second). Lengths in m, forces in N; the paper's stiffness
coefficients k are mm/N (s3 Sec. III.B: egg [3, 3, 9], empty cup [2, 2, 5], water cup
[3.5, 3.5, 9]) and are converted here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.control.interface import Task
from inhand.control.rigidity_forces import RigidityForceConfig
from inhand.errors import ConfigError
from inhand.kinematics.slsqp_tracking import PenetrationIkConfig
from inhand.spatial.rotations import normalize_axis

__all__ = [
    "PAPER_K_MM_PER_N",
    "FragileGraspTask",
    "RigidityConfig",
    "TrackPathTask",
]

FloatArray = NDArray[np.float64]

PAPER_K_MM_PER_N: dict[str, tuple[float, float, float]] = {
    "egg": (3.0, 3.0, 9.0),
    "cup_empty": (2.0, 2.0, 5.0),
    "cup_water": (3.5, 3.5, 9.0),
}
"""s3 Sec. III.B's stiffness coefficients [k_x, k_y, k_z], mm/N, in the hand's base frame."""


@dataclass(frozen=True, kw_only=True)
class RigidityConfig:
    """The controller's settings.

    Attributes:
        rate_hz: control rate, Hz.
        mode: ``"method"`` (s3: rigidity force planning, penetration targets, the outer force
            loop) or ``"baseline"`` (the paper's comparison: a fixed squeeze, no force planning).
        close_speed_m_s: how fast each fingertip closes on the object, m/s.
        stall_window_s: a closing fingertip touches once, over this window, s, ...
        stall_fraction: ... it advanced less than this fraction of its commanded advance.
            0.5: with the palm down the index fingertip meets the egg's flank and slides
            along it at 0.4 of its command while its push rises to 1.9 N, and the ring
            slides off the egg (the press then finds no k); a free fingertip advances ~1.0.
        press_steps_m: the press test's displacements past the touch point, m (identification
            of k, issue 10 part 4); a finger stops stepping once its push passes half the
            task's admissible force.
        press_settle_s: time to settle at each press step, s.
        press_speed_m_s: how fast the press moves from one depth to the next, m/s.
        k_mode: ``"identified"`` (the press test's k per finger) or ``"paper"`` (``k_paper``).
        k_paper_mm_per_n: the paper's [k_x, k_y, k_z] when ``k_mode == "paper"``, mm/N.
        baseline_squeeze_n: the baseline's fixed squeeze per finger, N (realised as a fixed
            depth k f along the contact normal).
        hold_ramp_s: time over which the hold's targets are blended in after the press, s.
        hold_s: time to settle on the planned forces before reporting HOLDING, s.
        kp_position, ki_position: PI gains on the tag's position error, 1/s, 1/s^2.
        kp_rotation: P gain on its orientation error, 1/s (rotation in the loop: FACTS s3).
            0.3: at 1/s the rolling fingertips turn the egg more than commanded and the
            correction winds up (6-7 deg off by the end of "RAL", tracking RMS 0.32-0.41
            mm); at 3/s up to 17 deg (tuned on seeds 3-4 of the egg).
        max_speed_m_s, max_rotation_deg_s: bounds of the commanded object motion.
        force_gain_per_s: the outer force loop's rate: each tick the targets move by
            ``force_gain_per_s dt k (f_planned - f_estimated)``, 1/s (0 disables it).
        max_force_offset_m: bound of the outer loop's accumulated offset per finger, m.
        reclose_fraction, reclose_after_s: a fingertip whose estimated push stays below this
            fraction of its plan this long, s, closes in again along its normal (at
            ``close_speed_m_s``) until it pushes: with the palm sideways the egg sags off
            the upper fingers once the hand-over lets go.
        tau_bias_s: time over which the no-contact servo torques are averaged at reset, s.
        penetration: ``"full"`` pushes each target by D_i = diag(k) f_ci (s3), ``"normal"``
            (default) by the normal component of f_ci only, the tangential part left to
            friction: on the egg, "full" displaced index and ring along the shell until one
            let go (11 of 19 waypoints), "normal" carried it through the letters.
        gravity_feedforward: add the hand's gravity holding torques over kp to the joint
            command (a kp 3 servo sags ~1.4 mm at the fingertip otherwise); the force estimate
            subtracts them either way.
        pose_window: camera frames averaged (relative to the grasp: see the controller).
        forces: the contact force planner's settings (mu, f_max and squeeze are replaced per
            task from its mass, friction and admissible force).
        ik: the penetration IK (SLSQP) settings.
    """

    rate_hz: float = 50.0
    mode: Literal["method", "baseline"] = "method"
    close_speed_m_s: float = 0.008
    stall_window_s: float = 0.2
    stall_fraction: float = 0.5
    press_steps_m: tuple[float, ...] = (0.001, 0.002, 0.003)
    press_settle_s: float = 0.5
    press_speed_m_s: float = 0.005
    k_mode: Literal["identified", "paper"] = "identified"
    k_paper_mm_per_n: tuple[float, float, float] = PAPER_K_MM_PER_N["egg"]
    baseline_squeeze_n: float = 1.0
    hold_ramp_s: float = 0.5
    hold_s: float = 0.6
    kp_position: float = 2.0
    ki_position: float = 1.0
    kp_rotation: float = 0.3
    max_speed_m_s: float = 0.01
    max_rotation_deg_s: float = 5.0
    force_gain_per_s: float = 2.0
    max_force_offset_m: float = 0.001
    reclose_fraction: float = 0.3
    reclose_after_s: float = 0.2
    tau_bias_s: float = 0.2
    gravity_feedforward: bool = True
    penetration: Literal["full", "normal"] = "normal"
    pose_window: int = 3
    forces: RigidityForceConfig = field(
        default_factory=lambda: RigidityForceConfig(mu=0.5, f_max_n=5.0, squeeze_n=0.5)
    )
    ik: PenetrationIkConfig = field(default_factory=PenetrationIkConfig)

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=(
                "rate_hz",
                "close_speed_m_s",
                "stall_window_s",
                "stall_fraction",
                "press_settle_s",
                "press_speed_m_s",
                "baseline_squeeze_n",
                "hold_s",
                "hold_ramp_s",
                "kp_position",
                "kp_rotation",
                "max_speed_m_s",
                "max_rotation_deg_s",
                "max_force_offset_m",
                "tau_bias_s",
            ),
            non_negative=("ki_position", "force_gain_per_s"),
        )
        if self.mode not in ("method", "baseline"):
            raise ConfigError(f"mode must be 'method' or 'baseline', got {self.mode!r}")
        if self.k_mode not in ("identified", "paper"):
            raise ConfigError(f"k_mode must be 'identified' or 'paper', got {self.k_mode!r}")
        steps = tuple(float(s) for s in self.press_steps_m)
        if len(steps) < 2 or not all(0 < s <= 0.01 for s in steps) or sorted(steps) != list(steps):
            raise ConfigError(
                f"press_steps_m must be >= 2 increasing displacements in (0, 10 mm], got {steps}"
            )
        object.__setattr__(self, "press_steps_m", steps)
        k = tuple(float(v) for v in self.k_paper_mm_per_n)
        if len(k) != 3 or not all(math.isfinite(v) and v > 0 for v in k):
            raise ConfigError(f"k_paper_mm_per_n must be 3 values > 0 mm/N, got {k}")
        if not (isinstance(self.pose_window, int) and self.pose_window >= 1):
            raise ConfigError(f"pose_window must be an integer >= 1, got {self.pose_window!r}")

    @property
    def dt(self) -> float:
        """Control period, s."""
        return 1.0 / self.rate_hz

    @property
    def k_paper_m_per_n(self) -> FloatArray:
        """The paper's k in m/N."""
        return np.asarray(self.k_paper_mm_per_n, dtype=float) * 1e-3


def _vector(value: object, name: str, n: int = 3) -> FloatArray:
    v = np.asarray(value, dtype=float)
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise ConfigError(f"{name} must be {n} finite numbers, got {value!r}")
    return v


@dataclass(frozen=True, kw_only=True)
class FragileGraspTask(Task):
    """Close on the object near ``center_B``, identify k, and hold it with the planned forces.

    The object's physical properties are the user's measurements (s3 Sec. III.A: "Object mass
    M is measured directly, and friction coefficient mu is set according to material
    properties"); its shape stays unknown.

    Attributes:
        center_B: where the object is held out to the hand, in B, m.
        mass_kg: the object's measured mass M, kg.
        mu: its friction coefficient with the fingertips.
        max_force_n: the most force one contact may put on it (its crush force with a margin),
            N.
        squeeze_n: the grasp's squeeze (rigidity internal force) per contact, N.
        g_B: gravity in the hand's base frame, m/s^2 (the hand's mounting: robot knowledge).
        approach_B: per finger, the direction it closes along in B (the hand's grasp layout);
            a finger not named closes towards ``center_B``.
    """

    center_B: FloatArray
    mass_kg: float
    mu: float
    max_force_n: float
    squeeze_n: float
    g_B: FloatArray
    approach_B: Mapping[str, FloatArray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_B", _vector(self.center_B, "center_B"))
        object.__setattr__(
            self,
            "approach_B",
            {k: normalize_axis(v, name=f"approach of {k}") for k, v in self.approach_B.items()},
        )
        object.__setattr__(self, "g_B", _vector(self.g_B, "g_B"))
        check_fields(self, positive=("mass_kg", "mu", "max_force_n", "squeeze_n"))
        if self.squeeze_n >= self.max_force_n:
            raise ConfigError(
                f"squeeze_n ({self.squeeze_n} N) must be below max_force_n ({self.max_force_n} N)"
            )


@dataclass(frozen=True, kw_only=True)
class TrackPathTask(Task):
    """Move the tag along ``path_T`` at ``speed_m_s``, holding its starting orientation.

    Attributes:
        path_T: waypoints of the tag's origin in the tag frame at the start of the task,
            (n, 3), m; the first is the start (zero).
        speed_m_s: the reference's speed along the path, m/s.
        dwell_s: the reference rests this long at each waypoint, s.
    """

    path_T: FloatArray
    speed_m_s: float
    dwell_s: float = 0.0

    def __post_init__(self) -> None:
        p = np.asarray(self.path_T, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2 or not np.all(np.isfinite(p)):
            raise ConfigError(f"path_T must be (n >= 2, 3) finite waypoints, got {p.shape}")
        object.__setattr__(self, "path_T", p)
        check_fields(self, positive=("speed_m_s",), non_negative=("dwell_s",))
