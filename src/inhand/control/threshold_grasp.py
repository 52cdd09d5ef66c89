"""The finger controller's task sequence for s4 (Sec. VI): touch, feel the hardness, grip,
keep the grip while the arm carries the object, twist, hold.

:class:`FingerSequencer` decides both fingers' tip velocities every 25 ms sample from what its
connection module (a :class:`~inhand.control.threshold_nodes.SensorLink`) returns and the joint
angles, and turns them into joint rates (Eq. 14). It runs the same in one process
(:class:`~inhand.control.threshold.ThresholdController`) and as the finger node of
``inhand up threshold``, where the link is a stream from the sensor node.

Hardness (Sec. VI, "the fingers will perform soft touch on object surface in order to explore
the object hardness"): the slope of the squeeze force (the mean of the two fingertips' total
normal forces) against the closure of the two tips (from the encoders, aligned with each
frame's exposure time) while both touch, through the search and a slow press of
``probe_depth_m``: hard when it exceeds ``hard_pair_stiffness_n_per_m``. Closure between the
two tips, not one tip's travel, so the object giving way in the hand-over does not read as
softness.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.stats import theilslopes

from inhand.control.interface import Status
from inhand.control.threshold_config import GripParameters, ThresholdConfig
from inhand.control.threshold_nodes import FingerController, SensorLink
from inhand.errors import ConfigError
from inhand.kinematics.s4_robot import S4Kinematics

__all__ = ["PHASES", "FingerSequencer", "HardnessEstimate"]

FloatArray = NDArray[np.float64]

PHASES = ("touch", "probe", "grip", "move", "twist", "hold", "done")
"""The sequence's phases in order (``move``: the arm carries, the fingers keep the grip)."""
_MAX_CONTACT_STIFFNESS = 1.0e4
"""N/m: the grip loop's stiffness when the fit found none (a force that jumped past F1)."""
_LOST_AFTER_S = 0.2
"""A gripping finger with no element in contact for this long has lost the object, s."""


@dataclass(frozen=True)
class HardnessEstimate:
    """What the first touch found.

    Attributes:
        hardness: ``"hard"`` or ``"soft"``.
        pair_stiffness_n_per_m: squeeze force per closure of the two tips, N/m.
        contact_stiffness_n_per_m: each contact's stiffness (twice the pair's), N/m.
        n_samples: frames the fit used.
    """

    hardness: str
    pair_stiffness_n_per_m: float
    contact_stiffness_n_per_m: float
    n_samples: int


class FingerSequencer:
    """Both fingers' thinking routines and task sequence (module docstring).

    Args:
        config: Table 2's settings and ours.
        kinematics: the robot's model.
        link: the connection module to the tactile sensor controller.
    """

    def __init__(self, config: ThresholdConfig, kinematics: S4Kinematics, link: SensorLink) -> None:
        self.config = config
        self.kin = kinematics
        self.fingers = kinematics.fingers
        self.finger_ctl = {f: FingerController(f, kinematics, link, config) for f in self.fingers}
        self.link = link
        self.hardness: HardnessEstimate | None = None
        self.grip: GripParameters | None = None
        """The grip parameters chosen from the hardness (None before the first touch ended)."""
        self.phase = "touch"
        self._tick = 0
        self._t0 = 0.0
        self._approach: dict[str, FloatArray] = {}
        self._closure: list[tuple[float, float]] = []
        self._fit: list[tuple[float, float, float]] = []
        self._probe_left = dict.fromkeys(self.fingers, 0.0)
        self._still_since: float | None = None
        self._lost_since: dict[str, float | None] = dict.fromkeys(self.fingers)
        self._twist_left = 0.0
        self._hold_s = 0.0
        self._hold_until: float | None = None

    def start_touch(self, t: float, approach_B: dict[str, tuple[float, float, float]]) -> None:
        """Begin the search: each finger closes along its ``approach_B`` (unit, in B)."""
        self.phase = "touch"
        self._t0 = t
        self._tick = 0
        self._approach = {f: np.asarray(approach_B[f], dtype=float) for f in self.fingers}
        self._closure, self._fit = [], []
        self._probe_left = dict.fromkeys(self.fingers, self.config.probe_depth_m)
        self._still_since = None
        self._lost_since = dict.fromkeys(self.fingers)
        for fc in self.finger_ctl.values():
            fc.motion.grip_n = self.config.stop_n

    def start_manipulate(self, t: float, twist_rad: float, hold_s: float) -> None:
        """Keep the grip while the arm carries (``move``), then twist by ``twist_rad`` about
        z_B, then hold ``hold_s``; needs a grip (a touch that reached HOLDING)."""
        if self.grip is None:
            raise ConfigError("manipulation needs a grip first: run the touch to HOLDING")
        self.phase = "move"
        self._twist_left = float(twist_rad)
        self._hold_s = float(hold_s)
        self._hold_until = None
        self._lost_since = dict.fromkeys(self.fingers)

    def sample(
        self, t: float, q_meas: FloatArray, q_cmd: FloatArray, *, arm_done: bool
    ) -> tuple[FloatArray, Status, str]:
        """One 25 ms sample: the fingers' joint rates (6, rad/s, f1 then f2), status, reason."""
        if self.phase in ("touch", "probe"):
            self._closure.append((t, self._tip_distance(q_meas)))
        in_contact = any(fc.motion.in_contact for fc in self.finger_ctl.values())
        every = max(1, round(self.config.free_dt / self.config.dt))
        if in_contact or self._tick % every == 0:
            for fc in self.finger_ctl.values():
                fc.analyze_pins()
        self._tick += 1
        v, status, reason = self._advance(t, q_meas, arm_done)
        rates = np.zeros(3 * len(self.fingers))
        for k, f in enumerate(self.fingers):
            fc = self.finger_ctl[f]
            fc.set_posture(q_cmd)
            rates[3 * k : 3 * k + 3] = fc.joint_rates(v[f])
        return rates, status, reason

    # -- phases -----------------------------------------------------------------------------
    def _advance(
        self, t: float, q_meas: FloatArray, arm_done: bool
    ) -> tuple[dict[str, FloatArray], Status, str]:
        dt = self.config.dt
        v = dict.fromkeys(self.fingers, np.zeros(3))
        status, reason = Status.OK, ""
        if self.phase in ("touch", "probe"):
            self._collect_fit_samples()
        if self.phase == "touch":
            v = {f: self.finger_ctl[f].touch_velocity(self._approach[f]) for f in self.fingers}
            if all(self.finger_ctl[f].motion.stop for f in self.fingers):
                self.phase = "probe"
            elif t - self._t0 > self.config.touch_timeout_s:
                why = f"no touch on both fingers within {self.config.touch_timeout_s} s"
                return v, Status.TIMEOUT, why
        elif self.phase == "probe":
            v = self._probe_velocities(dt)
            if all(d <= 0 for d in self._probe_left.values()):
                self._choose_grip()
        elif self.phase in ("grip", "move", "twist", "hold"):
            v = self._grip_velocities(t, q_meas)
            lost = self._check_lost(t)
            if lost:
                return dict.fromkeys(self.fingers, np.zeros(3)), Status.LOST_CONTACT, lost
            grip = self.phase == "grip"
            status = self._settle(t, v) if grip else self._manipulate(t, v, q_meas, arm_done)
        return v, status, reason

    def _probe_velocities(self, dt: float) -> dict[str, FloatArray]:
        out = {}
        for f in self.fingers:
            fc = self.finger_ctl[f]
            if fc.motion.evade:
                out[f] = fc.evade_velocity()
                self._probe_left[f] = 0.0
            elif self._probe_left[f] > 0:
                step = min(self._probe_left[f], self.config.probe_speed_m_s * dt)
                self._probe_left[f] -= step
                out[f] = (step / dt) * self._approach[f]
            else:
                out[f] = np.zeros(3)
        return out

    def _collect_fit_samples(self) -> None:
        fcs = [self.finger_ctl[f] for f in self.fingers]
        if not all(fc.motion.in_contact and fc.motion.frame_t is not None for fc in fcs):
            return
        t_frame = float(fcs[0].motion.frame_t)  # type: ignore[arg-type]
        if self._fit and self._fit[-1][0] == t_frame:
            return
        ts, ds = zip(*self._closure, strict=True)
        closure = float(np.interp(t_frame, ts, ds))
        force = float(np.mean([fc.motion.force_n_total for fc in fcs]))
        self._fit.append((t_frame, closure, force))

    def _classify(self) -> HardnessEstimate:
        cfg = self.config
        if len(self._fit) < 3:
            slope = math.inf  # the force jumped past F1 within two frames: nothing gave way
        else:
            a = np.asarray(self._fit)
            # Theil-Sen: the median of the pairwise slopes, robust to the ringing of the grasp
            # when the fingers stop (a few frames off the line)
            slope = -float(theilslopes(a[:, 2], a[:, 1])[0])
        hard = slope >= cfg.hard_pair_stiffness_n_per_m
        return HardnessEstimate(
            hardness="hard" if hard else "soft",
            pair_stiffness_n_per_m=slope,
            contact_stiffness_n_per_m=2.0 * slope,
            n_samples=len(self._fit),
        )

    def _inward(self, f: str, q: FloatArray) -> FloatArray:
        other = next(g for g in self.fingers if g != f)
        d = self.kin.tip_B(other, q) - self.kin.tip_B(f, q)
        return np.asarray(d / max(float(np.linalg.norm(d)), 1e-9))

    def _grip_velocities(self, t: float, q_meas: FloatArray) -> dict[str, FloatArray]:
        assert self.grip is not None
        return {
            f: self.finger_ctl[f].grip_velocity(
                self._inward(f, q_meas), self.grip, t, slip_raises=self.phase != "grip"
            )
            for f in self.fingers
        }

    def _check_lost(self, t: float) -> str:
        for f in self.fingers:
            if self.finger_ctl[f].motion.in_contact:
                self._lost_since[f] = None
                continue
            since = self._lost_since[f]
            if since is None:
                self._lost_since[f] = t
            elif t - since > _LOST_AFTER_S:
                return f"finger {f}: no element in contact for {t - since:.2f} s"
        return ""

    def _settle(self, t: float, v: dict[str, FloatArray]) -> Status:
        still = all(float(np.linalg.norm(x)) == 0.0 for x in v.values())
        if not still:
            self._still_since = None
            return Status.OK
        if self._still_since is None:
            self._still_since = t
        return Status.HOLDING if t - self._still_since >= self.config.settle_s else Status.OK

    def _manipulate(
        self, t: float, v: dict[str, FloatArray], q_meas: FloatArray, arm_done: bool
    ) -> Status:
        if self.phase == "move" and arm_done:
            self.phase = "twist" if self._twist_left > 0 else "hold"
        if self.phase == "twist":
            step = min(self._twist_left, self.config.twist_rate_rad_s * self.config.dt)
            self._twist_left -= step
            omega = np.array([0.0, 0.0, step / self.config.dt])
            c = 0.5 * sum(self.kin.tip_B(f, q_meas) for f in self.fingers)
            for f in self.fingers:
                v[f] = v[f] + np.cross(omega, self.kin.tip_B(f, q_meas) - c)
            if self._twist_left <= 0:
                self.phase = "hold"
        if self.phase == "hold":
            if self._hold_until is None:
                self._hold_until = t + self._hold_s
            if t >= self._hold_until:
                self.phase = "done"
        return Status.DONE if self.phase == "done" else Status.OK

    def _choose_grip(self) -> None:
        """The hardness from the first touch, and the grip it calls for (Sec. VI)."""
        self.hardness = h = self._classify()
        self.grip = g = self.config.hard if h.hardness == "hard" else self.config.soft
        for fc in self.finger_ctl.values():
            fc.motion.grip_n = g.grip_n
            fc.contact_stiffness_n_per_m = min(h.contact_stiffness_n_per_m, _MAX_CONTACT_STIFFNESS)
        self.phase = "grip"

    def _tip_distance(self, q: FloatArray) -> float:
        a, b = (self.kin.tip_B(f, q) for f in self.fingers)
        return float(np.linalg.norm(a - b))

    def telemetry(self, q_meas: FloatArray, q_cmd: FloatArray) -> dict[str, float | FloatArray]:
        """This sample's figures, units in the names."""
        out: dict[str, float | FloatArray] = {"phase": float(PHASES.index(self.phase))}
        for f in self.fingers:
            m = self.finger_ctl[f].motion
            out[f"{f}_total_normal_n"] = m.force_n_total
            out[f"{f}_element_sum_n"] = m.element_sum_n
            out[f"{f}_max_element_n"] = m.max_element_n
            out[f"{f}_centroid_change_m"] = m.max_centroid_change_m
            out[f"{f}_slip_speed_m_s"] = m.max_slip_speed_m_s
            out[f"{f}_slipping"] = float(m.slipping)
            out[f"{f}_stop"] = float(m.stop)
            out[f"{f}_evade"] = float(m.evade)
            out[f"{f}_grip_n"] = m.grip_n
            out[f"{f}_tip_cmd_B"] = self.kin.tip_B(f, q_cmd)
            out[f"{f}_tip_B"] = self.kin.tip_B(f, q_meas)
        if self.hardness is not None:
            out["pair_stiffness_n_per_m"] = self.hardness.pair_stiffness_n_per_m
        return out
