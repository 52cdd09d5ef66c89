"""The three controllers of s4's Fig. 7 and the messages between them (Sec. V, Figs. 8-10).

- :class:`TactileSensorController` (Sec. V.B): folds each dome frame into its contact state and
  answers the finger controller's requests: the pin status of every element against F1 / F2
  (Fig. 9, step 1) and the normal forces of listed elements (step 6).
- :class:`FingerController` (Sec. V.A, Fig. 8): a connection module (a :class:`SensorLink`: a
  direct call in one process, a transport between processes), thinking routines (the pin status
  analyzer, Fig. 9 steps 2-5 and 7; the velocity generator, Fig. 10 and Eq. 19; slip re-push),
  the motion information structure (:class:`MotionInformation`) and the hand/finger control
  module (resolved motion rate control, Eq. 14, on the Jacobian of Eq. 15).
- :class:`ArmController`: the motion instructor (a hand path) and the robot controller (the
  closed-form IK of Eqs. 5-13 at a bounded hand speed).

None of them sees the simulator: the sensor controller reads dome readings, the finger and arm
controllers joint angles and the robot's kinematics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from inhand.control.threshold_config import GripParameters, ThresholdConfig
from inhand.errors import ConfigError
from inhand.estimation.dome_contact import (
    DomeContactConfig,
    DomeContactState,
    initial_dome_contact,
    update_dome_contact,
)
from inhand.kinematics.s4_finger import rmrc_joint_rates
from inhand.kinematics.s4_robot import S4Kinematics
from inhand.sensors.dome_layout import DomeLayout
from inhand.sensors.readings import OpticalDomeReading

__all__ = [
    "ArmController",
    "FingerController",
    "MotionInformation",
    "NormalForceFeedback",
    "NormalForceRequest",
    "PinStatusFeedback",
    "PinStatusRequest",
    "SensorLink",
    "TactileSensorController",
]

FloatArray = NDArray[np.float64]


# -- messages (Fig. 9) -----------------------------------------------------------------------
@dataclass(frozen=True)
class PinStatusRequest:
    """Fig. 9 step 0: the finger controller asks for every element's status."""

    finger: str


@dataclass(frozen=True)
class PinStatusFeedback:
    """Fig. 9 step 1: the status flags of one dome's elements in its latest frame.

    Attributes:
        finger: which dome.
        t: the frame's exposure time, s (None before the first frame).
        status: per element 0 (below F1), 1 (above F1) or 2 (above F2), shape (n,); with
            thresholds on the total, every element carries the total's flag.
        in_contact: some element is above the contact threshold.
        slipping: some element's centroid changed by more than dr since the last frame, or it
            slides faster than the creep speed.
        max_centroid_change_m: the largest such change, m.
        max_slip_speed_m_s: the fastest element's slip speed, m/s.
    """

    finger: str
    t: float | None
    status: NDArray[np.int8]
    in_contact: bool
    slipping: bool
    max_centroid_change_m: float
    max_slip_speed_m_s: float


@dataclass(frozen=True)
class NormalForceRequest:
    """Fig. 9 step 5: the normal forces of the listed elements (all, when empty)."""

    finger: str
    elements: tuple[int, ...] = ()


@dataclass(frozen=True)
class NormalForceFeedback:
    """Fig. 9 step 6: the listed elements' normal forces.

    Attributes:
        finger: which dome.
        t: the frame's exposure time, s (None before the first frame).
        elements: the element indices, in the order of ``normal_n``.
        normal_n: their normal forces, N.
        total_normal_n: the fingertip's total normal force (the resultant of all 41 elements
            along the contact normal), N.
        max_element: the element with the highest normal force (-1: none in contact).
        direction_S: that element's direction cosines in the sensor frame S (Eq. 17).
    """

    finger: str
    t: float | None
    elements: tuple[int, ...]
    normal_n: FloatArray
    total_normal_n: float
    max_element: int
    direction_S: FloatArray


class SensorLink(Protocol):
    """The finger controller's connection module to the sensor controller."""

    def pin_status(self, request: PinStatusRequest) -> PinStatusFeedback: ...

    def normal_forces(self, request: NormalForceRequest) -> NormalForceFeedback: ...


# -- sensor controller (Sec. V.B) ------------------------------------------------------------
class TactileSensorController:
    """Per dome: the contact state from its frames; answers pin-status and normal-force requests.

    Args:
        fingers: the domes' fingers.
        layout: the domes' element layout.
        config: the thresholds (F1, F2, which force they apply to, dr, creep speed).
    """

    def __init__(
        self, fingers: tuple[str, ...], layout: DomeLayout, config: ThresholdConfig
    ) -> None:
        self.layout = layout
        self.config = config
        contact = DomeContactConfig(
            stop_element_n=config.stop_n,
            evade_element_n=config.evade_n,
            stop_total_n=config.stop_n,
            evade_total_n=config.evade_n,
            slip_centroid_change_m=config.centroid_change_m,
            contact_element_n=config.contact_n,
        )
        self._states = {f: initial_dome_contact(contact, layout) for f in fingers}
        self._slip_speed = {f: np.zeros(layout.n_elements) for f in fingers}

    def state(self, finger: str) -> DomeContactState:
        """The contact state of ``finger``'s dome."""
        return self._states[finger]

    def ingest(self, finger: str, reading: OpticalDomeReading) -> None:
        """Fold one delivered frame in (a repeated or invalid frame changes nothing)."""
        before = self._states[finger]
        after = update_dome_contact(before, reading)
        if after is not before:
            self._states[finger] = after
            v = np.asarray(reading.slip_speed_m_s, dtype=float)
            self._slip_speed[finger] = v if v.shape == (self.layout.n_elements,) else v * 0

    def fingertip_normal_n(self, finger: str) -> float:
        """The fingertip's total normal force, N: the resultant of its elements' force vectors
        along the contact normal. (The sum of the elements' own normal forces under-reads a deep
        contact: its rim elements' normals tilt away from the load, 0.64 of the true force on a
        171 N/m box at 0.5 N.)"""
        s = self._state(finger)
        if not s.in_contact:
            return 0.0
        return max(0.0, -float(s.total_force_S @ s.contact_normal_S))

    def pin_status(self, request: PinStatusRequest) -> PinStatusFeedback:
        """Fig. 9 step 1."""
        s = self._state(request.finger)
        if self.config.threshold_on == "total":
            fn = self.fingertip_normal_n(request.finger)
            flag = 2 if fn > self.config.evade_n else 1 if fn > self.config.stop_n else 0
            status = np.full(self.layout.n_elements, flag, dtype=np.int8)
        else:
            status = (s.stop_elements.astype(np.int8) + s.evade_elements.astype(np.int8)).astype(
                np.int8
            )
        loaded = s.element_normal_n > self.config.contact_n
        speed = np.where(loaded, self._slip_speed[request.finger], 0.0)
        creep = bool(np.any(speed > self.config.creep_speed_m_s))
        return PinStatusFeedback(
            finger=request.finger,
            t=s.t,
            status=status,
            in_contact=s.in_contact,
            slipping=s.slipping or creep,
            max_centroid_change_m=float(np.max(s.centroid_change_m, initial=0.0)),
            max_slip_speed_m_s=float(np.max(speed, initial=0.0)),
        )

    def normal_forces(self, request: NormalForceRequest) -> NormalForceFeedback:
        """Fig. 9 step 6."""
        s = self._state(request.finger)
        idx = request.elements or tuple(range(self.layout.n_elements))
        k = s.max_element
        return NormalForceFeedback(
            finger=request.finger,
            t=s.t,
            elements=idx,
            normal_n=s.element_normal_n[list(idx)].copy(),
            total_normal_n=self.fingertip_normal_n(request.finger),
            max_element=k,
            direction_S=self.layout.n_S[k].copy() if k >= 0 else np.zeros(3),
        )

    def _state(self, finger: str) -> DomeContactState:
        if finger not in self._states:
            raise ConfigError(f"no dome on finger {finger!r}; the domes are {sorted(self._states)}")
        return self._states[finger]


# -- finger controller (Sec. V.A) ------------------------------------------------------------
@dataclass
class MotionInformation:
    """Fig. 8's motion information structure of one finger.

    Attributes:
        v0_m_s: V0, the initial (search) speed, m/s.
        stop_n / evade_n: F1 / F2, N.
        evade_speed_m_s: |V_re|, m/s.
        stop / evade: the flags the pin status analyzer raised this sample.
        grip_n: the grip target, N (F1 until the grasp is chosen; raised by slip).
        last_raise_t: when the grip was last raised, s.
        force_n: the force the thresholds apply to (total or largest element), N.
        max_element_direction_S: direction cosines of the most loaded element (Eq. 17).
        slipping: slip or creep in the last sample.
        in_contact: some element touches.
        frame_t: exposure time of the frame the last feedback came from, s (None: none yet).
        force_n_total: the fingertip's total normal force, N (whatever the thresholds read).
        element_sum_n: the sum of the elements' own normal forces, N.
        max_element_n: the largest element's normal force, N.
        max_centroid_change_m: the largest centroid change since the previous frame, m.
        max_slip_speed_m_s: the fastest element's slip speed, m/s.
    """

    v0_m_s: float
    stop_n: float
    evade_n: float
    evade_speed_m_s: float
    stop: bool = False
    evade: bool = False
    grip_n: float = 0.0
    last_raise_t: float = -math.inf
    force_n: float = 0.0
    max_element_direction_S: FloatArray = field(default_factory=lambda: np.zeros(3))
    slipping: bool = False
    in_contact: bool = False
    frame_t: float | None = None
    force_n_total: float = 0.0
    element_sum_n: float = 0.0
    max_element_n: float = 0.0
    max_centroid_change_m: float = 0.0
    max_slip_speed_m_s: float = 0.0


class FingerController:
    """One finger's thinking routines and hand/finger control module (class docstring of the
    module; Figs. 8-10).

    Args:
        finger: its name.
        kinematics: the robot's model.
        link: the connection module to the sensor controller.
        config: Table 2's settings.
    """

    def __init__(
        self, finger: str, kinematics: S4Kinematics, link: SensorLink, config: ThresholdConfig
    ) -> None:
        self.finger = finger
        self.kin = kinematics
        self.link = link
        self.config = config
        self.motion = MotionInformation(
            v0_m_s=config.approach_speed_m_s,
            stop_n=config.stop_n,
            evade_n=config.evade_n,
            evade_speed_m_s=config.evade_speed_m_s,
            grip_n=config.stop_n,
        )
        self.last_feedback: PinStatusFeedback | None = None
        self.contact_stiffness_n_per_m = 1000.0
        """The contact's stiffness, N/m, for the grip loop (the first touch measures it)."""

    # thinking routines -------------------------------------------------------------------
    def analyze_pins(self) -> None:
        """The pin status analyzer: Fig. 9 steps 0-7 for this sample."""
        fb = self.link.pin_status(PinStatusRequest(self.finger))  # steps 0-2
        self.last_feedback = fb
        m = self.motion
        m.stop = m.evade = False  # step 3
        listed = tuple(int(i) for i in np.flatnonzero(fb.status >= 1))  # step 4
        m.stop = bool(listed)
        m.evade = bool(np.any(fb.status >= 2))
        forces = self.link.normal_forces(NormalForceRequest(self.finger, ()))  # steps 5-6
        m.force_n = (  # step 7: into the finger information
            forces.total_normal_n
            if self.config.threshold_on == "total"
            else float(np.max(forces.normal_n, initial=0.0))
        )
        m.max_element_direction_S = forces.direction_S
        m.slipping = fb.slipping
        m.in_contact = fb.in_contact
        m.frame_t = forces.t
        m.force_n_total = forces.total_normal_n
        m.element_sum_n = float(np.sum(forces.normal_n))
        m.max_element_n = float(np.max(forces.normal_n, initial=0.0))
        m.max_centroid_change_m = fb.max_centroid_change_m
        m.max_slip_speed_m_s = fb.max_slip_speed_m_s

    def touch_velocity(self, approach_B: FloatArray) -> FloatArray:
        """Fig. 10 during the search: V0 along ``approach_B``, zero on STOP, Eq. 19 on EVADE."""
        m = self.motion
        if m.evade:
            return self.evade_velocity()
        if m.stop:
            return np.zeros(3)
        return m.v0_m_s * approach_B

    def evade_velocity(self) -> FloatArray:
        """Eq. 19: -|V_re| (alpha_Gk, beta_Gk, gamma_Gk) of the most loaded element, in B."""
        R_BS = self.kin.R_BS(self.finger, self._q)
        return np.asarray(
            -self.motion.evade_speed_m_s * (R_BS @ self.motion.max_element_direction_S)
        )

    def grip_velocity(
        self, inward_B: FloatArray, grip: GripParameters, t: float, *, slip_raises: bool
    ) -> FloatArray:
        """Grip keeping: EVADE above F2; on slip (when ``slip_raises``) the target rises by dF,
        once per progress time and at most to the maximum, and the finger re-pushes; within the
        band it stands still. The push speed is the force error over the contact's stiffness
        (from the first touch) and the grip's response time, capped at v_p: a fixed v_p against
        a stiff contact and a 50 ms old reading would overshoot the band on every sample."""
        m, cfg = self.motion, self.config
        if m.evade:
            return self.evade_velocity()
        due = slip_raises and m.slipping and t - m.last_raise_t >= cfg.progress_time_s
        if due and m.grip_n < grip.max_grip_n:
            m.grip_n = min(grip.max_grip_n, m.grip_n + grip.increment_n)
            m.last_raise_t = t
        error = m.grip_n - m.force_n
        if abs(error) <= cfg.grip_band_n:
            return np.zeros(3)
        speed = error / (self.contact_stiffness_n_per_m * grip.response_time_s)
        speed = max(-grip.repush_speed_m_s, min(grip.repush_speed_m_s, speed))
        return speed * inward_B

    # hand/finger control module ----------------------------------------------------------
    def set_posture(self, q: FloatArray) -> None:
        """The joint vector the next Jacobian is taken at (rad, all 9 joints)."""
        self._q = np.asarray(q, dtype=float)

    def joint_rates(self, v_B: FloatArray) -> FloatArray:
        """Eq. 14: the finger's joint rates for the tip velocity ``v_B`` (m/s in B), rad/s."""
        J = self.kin.finger_jacobian_B(self.finger, self._q)
        return rmrc_joint_rates(J, v_B)


# -- arm controller --------------------------------------------------------------------------
class ArmController:
    """The motion instructor (a polyline of hand positions) and the robot controller (Eqs.
    5-13 each sample, the hand moving at a bounded speed along the polyline)."""

    def __init__(self, kinematics: S4Kinematics, speed_m_s: float) -> None:
        self.kin = kinematics
        self.speed = speed_m_s
        self._path: list[FloatArray] = []
        self._p: FloatArray = np.zeros(3)
        self._theta1 = 0.0

    def start(self, q: FloatArray, displacements_B: tuple[tuple[float, float, float], ...]) -> None:
        """Begin at the hand's current position; each displacement is a waypoint's offset
        from the previous one, m in B."""
        self._p = self.kin.hand_pose_B(q)[:3, 3].copy()
        self._theta1 = float(q[0])
        self._path = []
        p = self._p.copy()
        for d in displacements_B:
            p = p + np.asarray(d, dtype=float)
            self._path.append(p.copy())
        for w in self._path:
            self.kin.hand_ik(w, self._theta1)  # ConfigError now if a waypoint is out of reach

    @property
    def done(self) -> bool:
        """The hand has reached the last waypoint."""
        return not self._path

    def step(self, dt: float) -> tuple[float, float, float]:
        """Advance the hand by speed x dt along the path; the arm's joint targets, rad."""
        budget = self.speed * dt
        while self._path and budget > 0:
            d = self._path[0] - self._p
            n = float(np.linalg.norm(d))
            if n <= budget:
                self._p = self._path.pop(0)
                budget -= n
            else:
                self._p = self._p + d * (budget / n)
                budget = 0.0
        q = self.kin.hand_ik(self._p, self._theta1)
        self._theta1 = q[0]
        return q
