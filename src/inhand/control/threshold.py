"""The s4 threshold controller: arm, finger and tactile sensor controllers in one process
(:mod:`inhand.control.threshold_nodes`), run on the Plant protocol.

A :class:`~inhand.control.threshold_config.TouchTask` closes both fingers: the search at V0
until STOP (Fig. 10), a slow press of ``probe_depth_m`` to feel the hardness, then the grip
chosen for the class. Hardness (Sec. VI, "the fingers will perform soft touch on object surface
in order to explore the object hardness"): the slope of the squeeze force (the mean of the two
fingertips' total normal forces) against the closure of the two tips (from the encoders,
aligned with each frame's exposure time) while both touch: hard when it exceeds
``hard_pair_stiffness_n_per_m``. Closure between the two tips, not one tip's travel, so the
object giving way in the hand-over does not read as softness. The task reports HOLDING once the
grip has held still for ``settle_s``.

A :class:`~inhand.control.threshold_config.ManipulateTask` then moves the hand along a path with
the arm while each finger keeps its grip against slip (re-push at v_p, grip + dF per progress
time), then twists the object with the fingertips about z_B, then holds; DONE at the end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Command, ControlStatus, Observation, Status, Task
from inhand.control.threshold_config import (
    GripParameters,
    ManipulateTask,
    ThresholdConfig,
    TouchTask,
)
from inhand.control.threshold_nodes import ArmController, FingerController, TactileSensorController
from inhand.errors import ConfigError
from inhand.kinematics.s4_robot import S4Kinematics
from inhand.sensors.dome_layout import DomeLayout
from inhand.sensors.readings import OpticalDomeReading

__all__ = ["HardnessEstimate", "ThresholdController"]

FloatArray = NDArray[np.float64]

_MAX_CONTACT_STIFFNESS = 1.0e4
"""N/m: the grip loop's stiffness when the fit found none (a force that jumped past F1)."""
_PHASES = ("touch", "probe", "grip", "move", "twist", "hold", "done")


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


class ThresholdController:
    """s4's controllers composed (module docstring).

    Args:
        config: Table 2's settings and ours.
        kinematics: the robot's model.
        dome_sensors: per finger, the key of its dome reading in the observation.
        layout: the domes' element layout.
    """

    def __init__(
        self,
        config: ThresholdConfig,
        kinematics: S4Kinematics,
        *,
        dome_sensors: dict[str, str] | None = None,
        layout: DomeLayout | None = None,
    ) -> None:
        self.config = config
        self.kin = kinematics
        self.fingers = kinematics.fingers
        self.dome_sensors = dome_sensors or {f: f"{f}_dome" for f in self.fingers}
        self.sensor = TactileSensorController(self.fingers, layout or DomeLayout(), config)
        self.finger_ctl = {
            f: FingerController(f, kinematics, self.sensor, config) for f in self.fingers
        }
        self.arm = ArmController(kinematics, config.hand_speed_m_s)
        self.hardness: HardnessEstimate | None = None
        self._grip: GripParameters | None = None
        self._q = np.zeros(9)
        self._phase = "touch"
        self._task: Task | None = None

    # -- Controller protocol ---------------------------------------------------------------
    def reset(self, observation: Observation, task: Task) -> None:
        """Start ``task`` (a TouchTask or a ManipulateTask) from the current joint targets."""
        self._q = np.array(observation.q_command, dtype=float, copy=True)
        self._t0 = observation.t
        self._task = task
        self._tick = 0
        self._next_sample = observation.t
        self._qdot = np.zeros(9)
        self._status: tuple[Status, str] = (Status.OK, "")
        self._telemetry_now: dict[str, float | FloatArray] = {}
        self._still_since: float | None = None
        self._lost_since: dict[str, float | None] = dict.fromkeys(self.fingers)
        if isinstance(task, TouchTask):
            self._approach = {f: np.asarray(task.approach_B[f], dtype=float) for f in self.fingers}
            self._phase = "touch"
            self._closure: list[tuple[float, float]] = []
            self._probe_left = {f: self.config.probe_depth_m for f in self.fingers}
            self._fit: list[tuple[float, float, float]] = []
            for fc in self.finger_ctl.values():
                fc.motion.grip_n = self.config.stop_n
        elif isinstance(task, ManipulateTask):
            if self._grip is None:
                raise ConfigError("ManipulateTask needs a grasp first: run a TouchTask to HOLDING")
            self._phase = "move"
            self.arm.start(self._q, task.hand_path_B)
            self._twist_left = float(task.twist_rad)
            self._hold_until: float | None = None
        else:
            raise ConfigError(
                f"ThresholdController takes TouchTask or ManipulateTask, got {task!r}"
            )

    def step(self, observation: Observation) -> tuple[Command, ControlStatus]:
        """One servo tick (``servo_dt``): every ``dt`` (25 ms) a sample of the thinking
        routines sets the joint rates (Eq. 14); every tick the hand/finger control module
        integrates them into the joint targets, as the servo drivers ramp a velocity command."""
        t = observation.t
        if t >= self._next_sample - 1e-9:
            self._next_sample += self.config.dt
            self._status = self._sample(observation)
            self._telemetry_now = self._telemetry(np.asarray(observation.joints.q, dtype=float))
        sdt = self.config.servo_dt
        self._q = np.clip(self._q + self._qdot * sdt, self.kin.lower, self.kin.upper)
        if self._phase == "move":
            self._q[:3] = self.arm.step(sdt)
            if self.arm.done:
                self._phase = "twist" if self._twist_left > 0 else "hold"
        code, reason = self._status
        return Command(q_target=self._q.copy()), ControlStatus(
            code=code, reason=reason, telemetry=self._telemetry_now
        )

    def _sample(self, observation: Observation) -> tuple[Status, str]:
        """The 25 ms sample: sensor controller, pin status analyzers, velocity generators."""
        t = observation.t
        q_meas = np.asarray(observation.joints.q, dtype=float)
        for f in self.fingers:
            reading = observation.readings.get(self.dome_sensors[f])
            if isinstance(reading, OpticalDomeReading):
                self.sensor.ingest(f, reading)
        if self._phase in ("touch", "probe"):
            self._closure.append((t, self._tip_distance(q_meas)))
        in_contact = any(self.sensor.state(f).in_contact for f in self.fingers)
        decide = in_contact or self._tick % max(1, round(self.config.free_dt / self.config.dt)) == 0
        self._tick += 1
        if decide:
            for fc in self.finger_ctl.values():
                fc.analyze_pins()
        return self._advance(t, q_meas)

    # -- phases -----------------------------------------------------------------------------
    def _advance(self, t: float, q_meas: FloatArray) -> tuple[Status, str]:
        dt = self.config.dt
        v = dict.fromkeys(self.fingers, np.zeros(3))
        status, reason = Status.OK, ""
        if self._phase in ("touch", "probe"):
            self._collect_fit_samples()
        if self._phase == "touch":
            v = {f: self.finger_ctl[f].touch_velocity(self._approach[f]) for f in self.fingers}
            if all(self.finger_ctl[f].motion.stop for f in self.fingers):
                self._phase = "probe"
            elif t - self._t0 > self.config.touch_timeout_s:
                return (
                    Status.TIMEOUT,
                    f"no touch on both fingers within {self.config.touch_timeout_s} s",
                )
        elif self._phase == "probe":
            v = self._probe_velocities(dt)
            if all(d <= 0 for d in self._probe_left.values()):
                self.hardness = self._classify()
                self._grip = (
                    self.config.hard if self.hardness.hardness == "hard" else self.config.soft
                )
                for fc in self.finger_ctl.values():
                    fc.motion.grip_n = self._grip.grip_n
                    fc.contact_stiffness_n_per_m = min(
                        self.hardness.contact_stiffness_n_per_m, _MAX_CONTACT_STIFFNESS
                    )
                self._phase = "grip"
        elif self._phase in ("grip", "move", "twist", "hold"):
            v = self._grip_velocities(t, q_meas)
            lost = self._check_lost(t)
            if lost:
                return Status.LOST_CONTACT, lost
            grip = self._phase == "grip"
            status = self._settle(t, v) if grip else self._manipulate(t, v, q_meas)
        for f, vf in v.items():
            fc = self.finger_ctl[f]
            fc.set_posture(self._q)
            self._qdot[self.kin.finger_slice(f)] = fc.joint_rates(vf)
        return status, reason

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
        states = [self.sensor.state(f) for f in self.fingers]
        if not all(s.in_contact and s.t is not None for s in states):
            return
        t_frame = float(states[0].t)  # type: ignore[arg-type]
        if self._fit and self._fit[-1][0] == t_frame:
            return
        ts, ds = zip(*self._closure, strict=True)
        closure = float(np.interp(t_frame, ts, ds))
        force = float(np.mean([self.sensor.fingertip_normal_n(f) for f in self.fingers]))
        self._fit.append((t_frame, closure, force))

    def _classify(self) -> HardnessEstimate:
        cfg = self.config
        if len(self._fit) < 3:
            slope = math.inf  # the force jumped past F1 within two frames: nothing gave way
        else:
            a = np.asarray(self._fit)
            slope = float(-np.polyfit(a[:, 1], a[:, 2], 1)[0])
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
        assert self._grip is not None
        return {
            f: self.finger_ctl[f].grip_velocity(
                self._inward(f, q_meas), self._grip, t, slip_raises=self._phase != "grip"
            )
            for f in self.fingers
        }

    def _check_lost(self, t: float) -> str:
        for f in self.fingers:
            if self.sensor.state(f).in_contact:
                self._lost_since[f] = None
                continue
            since = self._lost_since[f]
            if since is None:
                self._lost_since[f] = t
            elif t - since > 0.2:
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

    def _manipulate(self, t: float, v: dict[str, FloatArray], q_meas: FloatArray) -> Status:
        task = self._task
        assert isinstance(task, ManipulateTask)
        if self._phase == "twist":
            step = min(self._twist_left, self.config.twist_rate_rad_s * self.config.dt)
            self._twist_left -= step
            omega = np.array([0.0, 0.0, step / self.config.dt])
            c = 0.5 * sum(self.kin.tip_B(f, q_meas) for f in self.fingers)
            for f in self.fingers:
                v[f] = v[f] + np.cross(omega, self.kin.tip_B(f, q_meas) - c)
            if self._twist_left <= 0:
                self._phase = "hold"
        if self._phase == "hold":
            if self._hold_until is None:
                self._hold_until = t + task.hold_s
            if t >= self._hold_until:
                self._phase = "done"
        return Status.DONE if self._phase == "done" else Status.OK

    # -- helpers ----------------------------------------------------------------------------
    def _tip_distance(self, q: FloatArray) -> float:
        a, b = (self.kin.tip_B(f, q) for f in self.fingers)
        return float(np.linalg.norm(a - b))

    @property
    def grip(self) -> GripParameters | None:
        """The grip parameters chosen from the hardness (None before the first touch ended)."""
        return self._grip

    def _telemetry(self, q_meas: FloatArray) -> dict[str, float | FloatArray]:
        """The last sample's figures (held between samples)."""
        out: dict[str, float | FloatArray] = {"phase": float(_PHASES.index(self._phase))}
        for f in self.fingers:
            s = self.sensor.state(f)
            m = self.finger_ctl[f].motion
            fb = self.finger_ctl[f].last_feedback
            out[f"{f}_total_normal_n"] = self.sensor.fingertip_normal_n(f)
            out[f"{f}_element_sum_n"] = s.total_normal_n
            out[f"{f}_max_element_n"] = float(np.max(s.element_normal_n, initial=0.0))
            out[f"{f}_centroid_change_m"] = float(np.max(s.centroid_change_m, initial=0.0))
            out[f"{f}_slip_speed_m_s"] = fb.max_slip_speed_m_s if fb else 0.0
            out[f"{f}_slipping"] = float(m.slipping)
            out[f"{f}_stop"] = float(m.stop)
            out[f"{f}_evade"] = float(m.evade)
            out[f"{f}_grip_n"] = m.grip_n
            out[f"{f}_tip_cmd_B"] = self.kin.tip_B(f, self._q)
            out[f"{f}_tip_B"] = self.kin.tip_B(f, q_meas)
        if self.hardness is not None:
            out["pair_stiffness_n_per_m"] = self.hardness.pair_stiffness_n_per_m
        return out
