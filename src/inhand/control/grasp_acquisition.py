"""Grasp acquisition without object knowledge: close until touch, then regulate force.

The s1 paper assumes a secure grasp (Sec. II.A). Here the hand reaches one itself: each fingertip
moves along its approach direction (from where it is towards the hand's grasp centre) until its
force sensor reports contact, then holds the s1 force law (Sec. II.B) about its force target
along that same direction. Nothing here reads the object's geometry. The small Cartesian steps are
mapped to joints by damped least squares, which stays continuous where a closed-form IK would
switch branches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.control.fingertips import FingertipState, finger_q, read_fingertips
from inhand.control.force_balance import balanced_forces, check_force_settings
from inhand.control.force_law import force_gain, push_distance
from inhand.control.interface import Command, ControlStatus, Observation, Status, Task
from inhand.control.tasks import GraspTask
from inhand.errors import ConfigError
from inhand.kinematics.chain import forward_kinematics
from inhand.kinematics.dls import dls_step
from inhand.kinematics.hand import FingerKind, HandKinematics

__all__ = ["GraspAcquisition", "GraspConfig"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class GraspConfig:
    """Grasp acquisition parameters.

    Attributes:
        f_desired_n: desired normal force per fingertip, N (s1 Sec. III: 5 N).
        lambda_m_per_n: force-law gain, m/N per tick (s1 Sec. III: 0.001; retuned to 0.0001
            for this hand's servo and contact stiffness: 0.0003 already oscillated with the
            object free in the grasp).
        loop_gain: when set, lambda is chosen per finger and tick as loop_gain / k with k the
            fingertip's stiffness along the push axis (servo gain through the Jacobian, in series
            with the pad), so the force loop is equally damped in every configuration; None:
            the fixed ``lambda_m_per_n``.
        max_push_m: bound on the force-law step per tick, m.
        approach_speed_m_s: fingertip speed before contact, m/s.
        contact_threshold_n: force magnitude that counts as touch, N.
        force_tolerance_n: |f - f_target| within which a finger counts as settled, N.
        balance_forces: give each finger a target from :func:`balanced_forces` (the thumb
            opposing the fingers pushes harder) instead of f_d for all (s1).
        f_min_n: lowest balanced target, N.
        f_max_n: highest balanced target, N.
        centroid_gain: once every finger touches, the fraction per tick by which every
            commanded fingertip moves back against the drift of the measured fingertip centroid
            from where it was at first full contact (beyond s1: force control alone leaves the
            object's position unregulated). 0 disables it.
        settle_time_s: every finger settled this long -> HOLDING, s. (The telemetry's
            ``fingers_in_contact`` counts the fingers touching, settled or not.)
        control_dt: control period, s.
    """

    f_desired_n: float = 5.0
    lambda_m_per_n: float = 0.0001
    loop_gain: float | None = 0.05
    max_push_m: float = 0.001
    approach_speed_m_s: float = 0.03
    contact_threshold_n: float = 0.3
    force_tolerance_n: float = 1.0
    settle_time_s: float = 0.3
    control_dt: float = 0.01
    balance_forces: bool = True
    f_min_n: float = 2.5
    f_max_n: float = 8.0
    centroid_gain: float = 0.05

    def __post_init__(self) -> None:
        for name in (
            "f_desired_n",
            "lambda_m_per_n",
            "max_push_m",
            "approach_speed_m_s",
            "contact_threshold_n",
            "force_tolerance_n",
            "settle_time_s",
            "control_dt",
            "f_min_n",
            "f_max_n",
        ):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ConfigError(f"GraspConfig.{name} must be finite and > 0, got {value}")
        check_force_settings(
            type(self).__name__,
            f_min_n=self.f_min_n,
            f_desired_n=self.f_desired_n,
            f_max_n=self.f_max_n,
            centroid_gain=self.centroid_gain,
            loop_gain=self.loop_gain,
        )


class GraspAcquisition:
    """Closes every finger on an unknown object and holds it (a :class:`Controller`)."""

    def __init__(self, config: GraspConfig, hand: HandKinematics) -> None:
        self.config = config
        self.hand = hand
        self._q_cmd = np.zeros(hand.n_joints)
        self._p_cmd: dict[str, FloatArray] = {}
        self._center = np.zeros(3)
        self._approach_W: dict[str, FloatArray] = {}
        self._centroid_ref: FloatArray | None = None
        self._settled_ticks = 0

    def reset(self, observation: Observation, task: Task) -> None:
        """Start closing from the current command towards ``task.center_W``."""
        if not isinstance(task, GraspTask):
            raise ConfigError(f"GraspAcquisition needs a GraspTask, got {type(task).__name__}")
        self._center = task.center_W
        self._approach_W = dict(task.approach_W)
        self._q_cmd = np.asarray(observation.q_command, dtype=float).copy()
        self._p_cmd = {}
        for f in self.hand.fingers:
            X_WL = forward_kinematics(f.chain, finger_q(f, self._q_cmd))
            self._p_cmd[f.name] = X_WL[:3, :3] @ f.tip_center_L + X_WL[:3, 3]
        self._settled_ticks = 0
        self._centroid_ref = None

    def step(self, observation: Observation) -> tuple[Command, ControlStatus]:
        """One tick: approach fingers not yet touching; force-regulate the others."""
        cfg = self.config
        tips = read_fingertips(self.hand, observation, min_force_n=cfg.contact_threshold_n)
        q_new = self._q_cmd.copy()
        all_settled = True
        telemetry: dict[str, float] = {}
        targets = self._targets(tips)
        anchor = self._anchor(tips)
        for f in self.hand.fingers:
            tip = tips[f.name]
            p = self._p_cmd[f.name]
            if tip.contact.valid:
                target = targets[f.name]
                # push along the closing direction: the force direction is tilted by friction,
                # and pushing along it slides the contact (measured: 6 vs 0.5 mm/s)
                n = self._approach(f.name, p)
                lam = force_gain(self.hand, f, finger_q(f, self._q_cmd), n, cfg.lambda_m_per_n,
                                 cfg.loop_gain)  # fmt: skip
                delta = push_distance(tip.contact.force_n, target, lam, cfg.max_push_m)
                p = p + delta * n + anchor
                settled = abs(tip.contact.force_n - target) <= cfg.force_tolerance_n
                telemetry[f"{f.name}_target_n"] = target
            else:
                p = p + cfg.approach_speed_m_s * cfg.control_dt * self._approach(f.name, p)
                settled = False
            all_settled &= settled
            telemetry[f"{f.name}_force_n"] = tip.contact.force_n
            # the thumb's abduction stays where it is, as in the closed-form IK (s1 Sec. III)
            held = (0,) if f.kind is FingerKind.THUMB else ()
            q_f = dls_step(f.chain, finger_q(f, self._q_cmd), f.tip_center_L, p, held=held)
            q_new[list(f.joint_indices)] = q_f
            # carry over the commanded point the finger can actually reach
            X_WL = forward_kinematics(f.chain, q_f)
            self._p_cmd[f.name] = X_WL[:3, :3] @ f.tip_center_L + X_WL[:3, 3]
        self._q_cmd = q_new
        telemetry["fingers_in_contact"] = float(sum(t.contact.valid for t in tips.values()))
        self._settled_ticks = self._settled_ticks + 1 if all_settled else 0
        needed = math.ceil(cfg.settle_time_s / cfg.control_dt - 1e-9)
        code = Status.HOLDING if self._settled_ticks >= needed else Status.OK
        return Command(q_target=q_new.copy()), ControlStatus(code=code, telemetry=telemetry)

    def _anchor(self, tips: dict[str, FingertipState]) -> FloatArray:
        """Common displacement of every commanded fingertip against the grasp's drift."""
        cfg = self.config
        if cfg.centroid_gain <= 0 or not all(t.contact.valid for t in tips.values()):
            return np.zeros(3)
        centres = [
            t.X_WL[:3, :3] @ f.tip_center_L + t.X_WL[:3, 3]
            for f, t in zip(self.hand.fingers, tips.values(), strict=True)
        ]
        centroid = np.mean(centres, axis=0)
        if self._centroid_ref is None:
            self._centroid_ref = centroid
        return -cfg.centroid_gain * (centroid - self._centroid_ref)

    def _approach(self, finger: str, p_W: FloatArray) -> FloatArray:
        """Unit closing direction of a finger not yet in contact."""
        if finger in self._approach_W:
            return self._approach_W[finger]
        d = self._center - p_W
        n = float(np.linalg.norm(d))
        return d / n if n > 1e-9 else np.zeros(3)

    def _targets(self, tips: dict[str, FingertipState]) -> dict[str, float]:
        """Each touching finger's force target: f_d, or balanced over the touching fingers."""
        cfg = self.config
        touching = [n for n, t in tips.items() if t.contact.valid]
        if not cfg.balance_forces or len(touching) < 2:
            return dict.fromkeys(touching, cfg.f_desired_n)
        normals = np.array([tips[n].normal_W for n in touching])
        f = balanced_forces(normals, cfg.f_desired_n, cfg.f_min_n, cfg.f_max_n)
        return dict(zip(touching, f.tolist(), strict=True))
