"""Grasp acquisition without object knowledge: close until touch, then regulate force.

The s1 paper assumes a secure grasp (Sec. II.A). Here the hand reaches one itself: each fingertip
moves along its approach direction (from where it is towards the hand's grasp centre) until its
force sensor reports contact, then keeps the grasp (:mod:`inhand.control.grasp_keeping`): the s1
force law (Sec. II.B) about its force target along that same direction, targets balanced over the
measured contact normals, and, once every finger touches, the fingertip centroid held where it
was at the first full contact. Nothing here reads the object's geometry. The small Cartesian
steps are mapped to joints by damped least squares, which stays continuous where a closed-form IK
would switch branches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.control.fingertips import finger_q, read_fingertips
from inhand.control.grasp_keeping import ForceKeepingConfig, keep_grasp, tip_centroid
from inhand.control.interface import Command, ControlStatus, Observation, Status, Task, fault_hold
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
        keeping: the force law, balanced targets and centroid hold of the touching fingers
            (:class:`ForceKeepingConfig`; the centroid reference is the measured fingertip
            centroid at the first tick every finger touches).
        approach_speed_m_s: fingertip speed before contact, m/s.
        contact_threshold_n: force magnitude that counts as touch, N.
        force_tolerance_n: |f - f_target| within which a finger counts as settled, N.
        settle_time_s: every finger settled this long -> HOLDING, s. (The telemetry's
            ``fingers_in_contact`` counts the fingers touching, settled or not.)
        control_dt: control period, s.
    """

    keeping: ForceKeepingConfig = field(default_factory=ForceKeepingConfig)
    approach_speed_m_s: float = 0.03
    contact_threshold_n: float = 0.3
    force_tolerance_n: float = 1.0
    settle_time_s: float = 0.3
    control_dt: float = 0.01

    def __post_init__(self) -> None:
        if not isinstance(self.keeping, ForceKeepingConfig):
            raise ConfigError(
                f"GraspConfig.keeping must be a ForceKeepingConfig, got {self.keeping!r}"
            )
        check_fields(
            self,
            positive=("approach_speed_m_s", "contact_threshold_n", "force_tolerance_n",
                      "settle_time_s", "control_dt"),
        )  # fmt: skip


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
        """One tick: approach fingers not yet touching; keep the grasp of the others."""
        if not self._p_cmd:  # reset() has not run
            return fault_hold(observation, "step before reset")
        cfg = self.config
        tips = read_fingertips(self.hand, observation, min_force_n=cfg.contact_threshold_n)
        if self._centroid_ref is None and all(t.contact.valid for t in tips.values()):
            self._centroid_ref = tip_centroid(self.hand, tips)
        # push along the closing direction: the force direction is tilted by friction, and
        # pushing along it slides the contact (measured: 6 vs 0.5 mm/s)
        push_W = {n: self._approach(n, p) for n, p in self._p_cmd.items()}
        keep = keep_grasp(
            cfg.keeping,
            self.hand,
            self._q_cmd,
            tips,
            push_W,
            # targets balance the measured contact normals; the approach axes are only the
            # task's guess of where the object is
            normals_W={n: t.normal_W for n, t in tips.items()},
            centroid_ref_W=self._centroid_ref,
        )
        q_new = self._q_cmd.copy()
        all_settled = True
        telemetry: dict[str, float] = {}
        for f in self.hand.fingers:
            tip = tips[f.name]
            p = self._p_cmd[f.name]
            if tip.contact.valid:
                target = keep.targets_n[f.name]
                p = p + keep.push_m[f.name] * push_W[f.name] + keep.anchor_W
                settled = abs(tip.contact.force_n - target) <= cfg.force_tolerance_n
                telemetry[f"{f.name}_target_n"] = target
            else:
                p = p + cfg.approach_speed_m_s * cfg.control_dt * push_W[f.name]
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

    def _approach(self, finger: str, p_W: FloatArray) -> FloatArray:
        """Unit closing direction of a finger: the task's, or towards the grasp centre."""
        if finger in self._approach_W:
            return self._approach_W[finger]
        d = self._center - p_W
        n = float(np.linalg.norm(d))
        return d / n if n > 1e-9 else np.zeros(3)
