"""Settings and tasks of the s4 threshold controller (Sec. V-VI, Table 2).

Which force each threshold applies to (issue 11): with ``threshold_on="total"`` (the default)
F1, F2 and the grip target apply to each fingertip's **total** normal force, the sum of its 41
element forces; with ``"element"`` to the **largest element's** normal force, as s4 reads its
pins. A soft dome spreads one contact over several elements, so per-element thresholds let the
total run several times higher (FACTS, s4: they crushed a 0.5 g box). Slip is read per element:
a centroid change above dr between two samples, or (creep) an element sliding faster than
``creep_speed_m_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from inhand.checks import check_fields
from inhand.control.interface import Task
from inhand.errors import ConfigError

__all__ = [
    "GripParameters",
    "ManipulateTask",
    "ThresholdConfig",
    "ThresholdOn",
    "TouchTask",
]

ThresholdOn = Literal["total", "element"]


@dataclass(frozen=True, kw_only=True)
class GripParameters:
    """How hard to hold, chosen from the hardness class (Sec. VI: "controlling grip force and
    re-push velocity").

    Attributes:
        grip_n: the grip target after the first touch, N (Table 2's F1: the finger stops there).
        increment_n: dF, the grip raised on each slip, N (Table 2: 0.08).
        max_grip_n: the grip never rises above this, N (below F2, and for a soft object below
            what crushes it).
        repush_speed_m_s: v_p, the finger's speed while re-pushing, m/s (Table 2: 2 mm/s): the
            cap of the grip loop's speed.
        response_time_s: the grip loop's time constant, s: the push speed is the force error
            over (contact stiffness x this), capped at v_p. Four times the dome's 50 ms
            reading age keeps the loop from ringing.
    """

    grip_n: float
    increment_n: float
    max_grip_n: float
    repush_speed_m_s: float
    response_time_s: float = 0.2

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=(
                "grip_n", "increment_n", "max_grip_n", "repush_speed_m_s", "response_time_s"
            ),
        )  # fmt: skip
        if self.grip_n > self.max_grip_n:
            raise ConfigError(f"grip_n {self.grip_n} N exceeds max_grip_n {self.max_grip_n} N")


def _hard() -> GripParameters:
    return GripParameters(grip_n=1.0, increment_n=0.08, max_grip_n=1.6, repush_speed_m_s=2e-3)


def _soft() -> GripParameters:
    return GripParameters(grip_n=0.4, increment_n=0.04, max_grip_n=0.7, repush_speed_m_s=1e-3)


@dataclass(frozen=True, kw_only=True)
class ThresholdConfig:
    """The finger, sensor and arm controllers' settings (s4 Table 2 where it has them).

    Attributes:
        dt: the finger controller's sampling interval, s (Table 2: 25 ms).
        servo_dt: the servo drivers' interval, s: the joint targets ramp at the commanded
            rates between samples (a target stepped every 25 ms kicks a light object: 3.9 N
            peaks on a 5 g box at 5 mm/s, 0.56 N when ramped).
        free_dt: the velocity generator's interval while no element touches, s (Table 2: the
            finger's other interval, 100 ms).
        stop_n: F1, N (Table 2: 0.5).
        evade_n: F2, N (Table 2: 1.8).
        threshold_on: ``"total"`` or ``"element"`` (module docstring).
        centroid_change_m: dr, m (Table 2: 0.004 mm).
        creep_speed_m_s: an element sliding faster than this reads as slip (creep), m/s.
        progress_time_s: dt of Table 2, s: the grip rises at most once per this time.
        approach_speed_m_s: V0, the fingertips' closing speed before the first touch, m/s.
        evade_speed_m_s: |V_re| of Eq. 19, m/s.
        contact_n: an element above this force is in contact, N.
        probe_depth_m: how far each fingertip presses on after the first touch to feel the
            hardness, m.
        probe_speed_m_s: its speed, m/s.
        hard_pair_stiffness_n_per_m: the squeeze's force per closure of the two tips above
            which the object reads as hard, N/m (the pair's stiffness is half each contact's).
        hard / soft: the grip parameters of each class.
        grip_band_n: the grip holds still within this of its target, N.
        settle_s: time the grip must hold still before the grasp reports HOLDING, s.
        hand_speed_m_s: the arm's hand speed along its path, m/s.
        twist_rate_rad_s: the fingers' twist rate, rad/s.
        touch_timeout_s: the approach gives up after this, s.
    """

    dt: float = 0.025
    servo_dt: float = 0.0025
    free_dt: float = 0.1
    stop_n: float = 0.5
    evade_n: float = 1.8
    threshold_on: ThresholdOn = "total"
    centroid_change_m: float = 0.004e-3
    creep_speed_m_s: float = 0.5e-3
    progress_time_s: float = 0.1
    approach_speed_m_s: float = 5e-3
    evade_speed_m_s: float = 2e-3
    contact_n: float = 0.03
    probe_depth_m: float = 0.3e-3
    probe_speed_m_s: float = 1e-3
    hard_pair_stiffness_n_per_m: float = 450.0
    hard: GripParameters = field(default_factory=_hard)
    soft: GripParameters = field(default_factory=_soft)
    grip_band_n: float = 0.05
    settle_s: float = 0.3
    hand_speed_m_s: float = 0.02
    twist_rate_rad_s: float = math.radians(5.0)
    touch_timeout_s: float = 8.0

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=(
                "dt", "servo_dt", "free_dt", "stop_n", "evade_n", "centroid_change_m",
                "creep_speed_m_s",
                "progress_time_s", "approach_speed_m_s", "evade_speed_m_s", "contact_n",
                "probe_depth_m", "probe_speed_m_s", "hard_pair_stiffness_n_per_m",
                "grip_band_n", "settle_s", "hand_speed_m_s", "twist_rate_rad_s",
                "touch_timeout_s",
            ),
        )  # fmt: skip
        if self.threshold_on not in ("total", "element"):
            raise ConfigError(
                f"threshold_on must be 'total' or 'element', got {self.threshold_on!r}"
            )
        if not self.stop_n < self.evade_n:
            raise ConfigError(
                f"F1 stop_n {self.stop_n} N must be below F2 evade_n {self.evade_n} N"
            )
        for name in ("hard", "soft"):
            g: GripParameters = getattr(self, name)
            if g.max_grip_n >= self.evade_n:
                raise ConfigError(
                    f"{name}.max_grip_n {g.max_grip_n} N must stay below F2 {self.evade_n} N"
                )


@dataclass(frozen=True, kw_only=True)
class TouchTask(Task):
    """Close both fingers on an object between them: touch softly, feel its hardness, grip.

    Attributes:
        approach_B: per finger, the unit direction it closes along, in B (robot knowledge: the
            fingers face each other across x_B).
    """

    approach_B: dict[str, tuple[float, float, float]] = field(
        default_factory=lambda: {"f1": (1.0, 0.0, 0.0), "f2": (-1.0, 0.0, 0.0)}
    )


@dataclass(frozen=True, kw_only=True)
class ManipulateTask(Task):
    """Move the held object: the arm carries the hand along ``path_B``, then the fingers twist.

    Attributes:
        hand_path_B: hand displacements from where it is now, m, in B, one per waypoint (e.g.
            lift along +y, then forward along z).
        twist_rad: then the fingertips turn the object about z_B by this, rad (0: no twist).
        hold_s: hold still at the end, s.
    """

    hand_path_B: tuple[tuple[float, float, float], ...] = ()
    twist_rad: float = 0.0
    hold_s: float = 0.5
