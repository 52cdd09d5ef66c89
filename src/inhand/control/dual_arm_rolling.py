"""Joint-impedance control of two planar arms that squeeze and roll an object between disc hands.

This plays the role of the human teleoperator of s5 Sec. 5 (Fig. 6c): a scripted motion of the
pair of hands. The script (:class:`DualArmRollingTask`) gives, over time, the pair frame G: the
midpoint of the two hand centres ``center_W``, the direction ``angle_rad`` of the line from hand 1
to hand 2, a ``shear_m`` (hand 1 moves +shear along G's y, hand 2 -shear, which rolls the object
between the hands), a lower bound on the hand-centre ``separation_m`` and the ``squeeze_n``.

Squeeze without a force sensor: the servos are joint-space springs ``tau = kp (q_target - q)``
(plus damping), so a static hand force f needs ``q_target = q + kp^-1 J^T f``. Each tick, the
geometric hand targets are placed at the *measured* separation of the hands along G's x (from the
encoders and the arm's forward kinematics, Eq. 8), or at the script's separation when that is
larger (opening), and the offset ``kp^-1 J(q)^T f`` with ``f = +-squeeze u_G`` is added. Along G's
x the pair's difference is thus force-controlled (the grasp adapts to the object's width and tilt
without knowing them) while its common mode and everything along G's y follow the script.
With no object between the hands they close at the speed the damping allows.

Honesty: the controller sees the encoders, the time, its arms' kinematics and servo stiffness,
and the task; never the object or the simulator.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.control.interface import Command, ControlStatus, Observation, Status, Task, fault_hold
from inhand.errors import ConfigError
from inhand.kinematics.planar_arm import (
    PlanarArm,
    planar_arm_ik,
    planar_arm_jacobian,
    planar_arm_pose,
)

__all__ = [
    "DualArmRolling",
    "DualArmRollingConfig",
    "DualArmRollingTask",
    "PairKeyframe",
    "pair_targets",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class PairKeyframe:
    """The pair of hands at one instant of the script.

    Attributes:
        t_s: time since the task started, s.
        center_W: midpoint of the two hand centres in {W}, m, (x, y).
        angle_rad: direction of the line from hand 1 to hand 2, from W's x axis, rad.
        separation_m: hand-centre distance the hands are driven to when it is larger than the
            measured one (opening); below it the squeeze acts, m (> 0).
        shear_m: displacement of hand 1 along G's y (hand 2: the opposite), m.
        squeeze_n: force each hand presses towards the other, N (>= 0).
        pivot: the point that moves along the min-jerk profile on the way to this keyframe
            while the pair turns about it: 0 the midpoint, 1 hand 1's centre, 2 hand 2's
            (e.g. 1 turns the pair about a still hand 1).
    """

    t_s: float
    center_W: tuple[float, float]
    angle_rad: float
    separation_m: float
    shear_m: float = 0.0
    squeeze_n: float = 0.0
    pivot: int = 0

    def __post_init__(self) -> None:
        if self.pivot not in (0, 1, 2):
            raise ConfigError(
                f"keyframe pivot must be 0 (midpoint), 1 or 2 (a hand), got {self.pivot}"
            )
        if len(self.center_W) != 2 or not all(math.isfinite(v) for v in self.center_W):
            raise ConfigError(
                f"PairKeyframe.center_W must be two finite numbers (m), got {self.center_W!r}"
            )
        check_fields(
            self,
            positive=("separation_m",),
            non_negative=("t_s", "squeeze_n"),
            finite=("angle_rad", "shear_m"),
        )


@dataclass(frozen=True, kw_only=True)
class DualArmRollingTask(Task):
    """A scripted motion of the pair of hands.

    Attributes:
        keyframes: at least one; times strictly increasing from 0. Between keyframes every
            quantity moves along a minimum-jerk profile (zero velocity at each keyframe).
    """

    keyframes: tuple[PairKeyframe, ...]

    def __post_init__(self) -> None:
        kf = tuple(self.keyframes)
        if not kf:
            raise ConfigError("a DualArmRollingTask needs at least one keyframe, got none")
        if kf[0].t_s != 0.0:
            raise ConfigError(f"the first keyframe must be at t_s = 0, got {kf[0].t_s}")
        times = [k.t_s for k in kf]
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise ConfigError(f"keyframe times must increase strictly, got {times}")
        object.__setattr__(self, "keyframes", kf)

    @property
    def duration_s(self) -> float:
        """Time of the last keyframe, s."""
        return self.keyframes[-1].t_s

    def at(self, t_s: float) -> PairKeyframe:
        """The pair at time ``t_s`` (clamped to the script), min-jerk between keyframes."""
        kf = self.keyframes
        if t_s <= 0.0 or len(kf) == 1:
            return kf[0]
        if t_s >= kf[-1].t_s:
            return kf[-1]
        i = int(np.searchsorted([k.t_s for k in kf], t_s, side="right")) - 1
        a, b = kf[i], kf[i + 1]
        s = (t_s - a.t_s) / (b.t_s - a.t_s)
        # min-jerk weight; rounding can put it a hair outside [0, 1] near the ends, which gave a
        # squeeze of -1e-15 N (refused by the keyframe's check) on the way to a zero squeeze
        w = min(max(s**3 * (10.0 - 15.0 * s + 6.0 * s**2), 0.0), 1.0)

        def mix(x: float, y: float) -> float:
            return x + w * (y - x)

        pa, pb = _pivot_point(a, b.pivot), _pivot_point(b, b.pivot)
        p = pa + w * (pb - pa)
        out = PairKeyframe(
            t_s=t_s,
            center_W=(0.0, 0.0),
            angle_rad=mix(a.angle_rad, b.angle_rad),
            separation_m=mix(a.separation_m, b.separation_m),
            shear_m=mix(a.shear_m, b.shear_m),
            squeeze_n=mix(a.squeeze_n, b.squeeze_n),
        )
        c = p - (_pivot_point(out, b.pivot) - np.zeros(2))
        return PairKeyframe(
            t_s=t_s,
            center_W=(float(c[0]), float(c[1])),
            angle_rad=out.angle_rad,
            separation_m=out.separation_m,
            shear_m=out.shear_m,
            squeeze_n=out.squeeze_n,
        )


@dataclass(frozen=True, kw_only=True)
class DualArmRollingConfig:
    """Controller parameters (robot knowledge).

    Attributes:
        kp_nm_per_rad: the servos' joint stiffness, N m/rad (the robot's, not a tuning knob).
    """

    kp_nm_per_rad: float

    def __post_init__(self) -> None:
        check_fields(self, positive=("kp_nm_per_rad",))


def pair_targets(
    pair: PairKeyframe, separation_m: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Hand-centre targets (p_W1, p_W2) at ``separation_m`` and the unit vector u from 1 to 2."""
    u = np.array([math.cos(pair.angle_rad), math.sin(pair.angle_rad)])
    v = np.array([-u[1], u[0]])
    c = np.asarray(pair.center_W, dtype=float)
    half = 0.5 * separation_m
    return c - half * u + pair.shear_m * v, c + half * u - pair.shear_m * v, u


def _pivot_point(pair: PairKeyframe, pivot: int) -> FloatArray:
    """Position of the pivot (0 midpoint, 1/2 a hand centre) of ``pair`` at its separation."""
    if pivot == 0:
        return np.asarray(pair.center_W, dtype=float)
    p1, p2, _ = pair_targets(pair, pair.separation_m)
    return p1 if pivot == 1 else p2


class DualArmRolling:
    """Squeeze and roll an object between two disc hands along a scripted pair motion.

    Joint vector: arm 1 (shoulder, elbow), then arm 2 (shoulder, elbow).

    Args:
        config: servo stiffness.
        arms: the two arms' kinematic models (arm 1, arm 2).
    """

    def __init__(self, config: DualArmRollingConfig, arms: Sequence[PlanarArm]) -> None:
        if len(arms) != 2:
            raise ConfigError(f"DualArmRolling needs exactly two arms, got {len(arms)}")
        self.config = config
        self.arms = (arms[0], arms[1])
        self._task: DualArmRollingTask | None = None
        self._t0 = 0.0
        self._last = np.zeros(4)

    def reset(self, observation: Observation, task: Task) -> None:
        """Start the script now, holding the current command until the first step."""
        if not isinstance(task, DualArmRollingTask):
            raise ConfigError(
                f"DualArmRolling needs a DualArmRollingTask, got {type(task).__name__}"
            )
        self._task = task
        self._t0 = observation.t
        self._last = np.asarray(observation.q_command, dtype=float).copy()

    def step(self, observation: Observation) -> tuple[Command, ControlStatus]:
        """One tick: script pose now, measured separation, IK + squeeze offset per arm."""
        if self._task is None:
            return fault_hold(observation, "step before reset")
        t = observation.t - self._t0
        pair = self._task.at(t)
        q = np.asarray(observation.joints.q, dtype=float)
        p1 = planar_arm_pose(self.arms[0], q[:2])[:2]
        p2 = planar_arm_pose(self.arms[1], q[2:])[:2]
        _, _, u = pair_targets(pair, 1.0)
        measured = float(np.dot(p2 - p1, u))
        separation = max(pair.separation_m, measured)
        t1, t2, u = pair_targets(pair, separation)
        q_target = np.empty(4)
        for i, (arm, p, f) in enumerate(
            ((self.arms[0], t1, pair.squeeze_n * u), (self.arms[1], t2, -pair.squeeze_n * u))
        ):
            ik = planar_arm_ik(arm, p)
            if not ik.reachable:
                return Command(q_target=self._last.copy()), ControlStatus(
                    code=Status.UNREACHABLE,
                    reason=f"hand {i + 1} target {np.round(p, 4).tolist()} m is out of reach "
                    f"(miss {ik.position_error_m * 1e3:.1f} mm)",
                )
            J = planar_arm_jacobian(arm, ik.q)[:2]  # (2, 2)
            q_target[2 * i : 2 * i + 2] = ik.q + J.T @ f / self.config.kp_nm_per_rad
        # keep each joint on the branch nearest the last command (no 2 pi jumps)
        q_target = self._last + np.angle(np.exp(1j * (q_target - self._last)))
        self._last = q_target.copy()
        done = t >= self._task.duration_s
        return Command(q_target=q_target), ControlStatus(
            code=Status.DONE if done else Status.OK,
            telemetry={
                "separation_measured_m": measured,
                "squeeze_command_n": pair.squeeze_n,
                "script_t_s": t,
            },
        )
