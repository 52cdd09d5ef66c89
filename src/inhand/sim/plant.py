"""SimPlant: a MuJoCo world behind the Plant protocol, with its Truth kept apart.

This package is the only one that steps MuJoCo. The plant owns MjModel and MjData; controllers
receive :class:`~inhand.control.interface.Observation` objects holding plain readings.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Command, Observation
from inhand.errors import ConfigError, ModelError, PlantFailure
from inhand.sensors.readings import JointState, Reading
from inhand.sensors.sampled import ScheduledSensor, SkippableSensor
from inhand.sensors.stages import TIME_EPS_S
from inhand.sim.truth import Truth
from inhand.sim.watch import world_built
from inhand.spatial.transforms import invert, make

__all__ = ["SimPlant", "SimPlantConfig", "SimSensor", "SimulationFailure"]

FloatArray = NDArray[np.float64]

_BAD_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADCTRL,
    mujoco.mjtWarning.mjWARN_CONTACTFULL,
    mujoco.mjtWarning.mjWARN_CNSTRFULL,
)


class SimulationFailure(PlantFailure):
    """The simulation diverged or MuJoCo raised a warning; the trial fails with this reason."""


class SimSensor(Protocol):
    """A sensor model bound to a compiled model: called every physics step.

    A sensor that is also a :class:`~inhand.sensors.sampled.ScheduledSensor` (every
    :class:`~inhand.sensors.sampled.SampledSensor`) is driven apart instead: sampled only on
    the steps where a sample is due, delivered only when the plant is read.
    """

    @property
    def name(self) -> str:
        """Key of the reading in ``Observation.readings``."""
        ...

    def read(self, data: mujoco.MjData, rng: np.random.Generator) -> Reading:
        """The reading the device reports now (after its rate and delay stages)."""
        ...


class JointSensor(Protocol):
    """The joint encoders."""

    def read(self, data: mujoco.MjData, rng: np.random.Generator) -> JointState:
        """The encoder reading the device reports now."""
        ...


@dataclass(frozen=True, kw_only=True)
class SimPlantConfig:
    """Names that tie a compiled scene to the plant.

    Attributes:
        actuators: position actuators in the robot's joint-vector order.
        palm_body: body whose frame is the controller's {W}.
        object_body: the manipulated object's body.
        object_geom: the object's collision geom.
        finger_geoms: per finger, its fingertip sensor geom (for Truth).
        handover_equality: the weld that holds the object out to the hand, or "" if none.
        crush_force_n: normal force of one contact of the hand on the object above which it
            breaks, N: the sum over the contacts of one hand body (a fingertip, a link), checked
            after every physics step (None: unbreakable). Per contact because that is where
            a shell cracks or a cup wall buckles (FACTS, s4: a soft dome spreads one contact
            over many taxels; the limit is per fingertip).
    """

    actuators: tuple[str, ...]
    palm_body: str
    object_body: str
    object_geom: str
    finger_geoms: Mapping[str, str] = field(default_factory=dict)
    handover_equality: str = ""
    crush_force_n: float | None = None


def _scheduled(sensor: object) -> ScheduledSensor | None:
    """The sensor as one the plant samples on schedule, or None for one read every step."""
    return sensor if isinstance(sensor, ScheduledSensor) else None


def _skipper(sensor: object) -> SkippableSensor | None:
    """The sensor as one that can skip a sample nobody reads, or None."""
    return sensor if isinstance(sensor, SkippableSensor) and sensor.skippable else None


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str, what: str) -> int:
    i = int(mujoco.mj_name2id(model, kind, name))
    if i < 0:
        raise ModelError(f"the scene has no {what} named {name!r}")
    return i


class SimPlant:
    """MuJoCo world + sensor models behind read / write / step, with Truth apart.

    Args:
        model: the compiled scene (autoreset is disabled here: a diverged step fails the trial).
        config: names tying the scene to the plant.
        joint_sensor: the joint encoders.
        sensors: the other sensors.
        rng: the generator every sensor draws its noise from (the encoders first, then the
            sensors in their order, on every step where a sample is due).

    A :class:`~inhand.sensors.sampled.ScheduledSensor` takes its sample on the physics steps
    where one is due and is delivered when the plant is read, so the steps between its samples
    cost it nothing; any other sensor is read on every step. Both give the readings a sensor
    stepped on its own would (the same samples, noise draws and reading objects).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        config: SimPlantConfig,
        joint_sensor: JointSensor,
        sensors: Sequence[SimSensor],
        rng: np.random.Generator,
    ) -> None:
        self.model = model
        self.config = config
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        self.data = mujoco.MjData(model)
        self._rng = rng
        self._joint_sensor = joint_sensor
        self._sensors = tuple(sensors)
        names = [s.name for s in self._sensors]
        if len(set(names)) != len(names):
            raise ConfigError(f"sensor names must be unique, got {names}")
        act = mujoco.mjtObj.mjOBJ_ACTUATOR
        self._act_ids = np.array([_id(model, act, a, "actuator") for a in config.actuators])
        self._palm = _id(model, mujoco.mjtObj.mjOBJ_BODY, config.palm_body, "body")
        self._obj = _id(model, mujoco.mjtObj.mjOBJ_BODY, config.object_body, "body")
        self._obj_geom = _id(model, mujoco.mjtObj.mjOBJ_GEOM, config.object_geom, "geom")
        self._finger_geoms = {
            f: _id(model, mujoco.mjtObj.mjOBJ_GEOM, g, "geom")
            for f, g in config.finger_geoms.items()
        }
        self._eq = (
            _id(model, mujoco.mjtObj.mjOBJ_EQUALITY, config.handover_equality, "equality")
            if config.handover_equality
            else -1
        )
        root = int(model.body_rootid[self._palm])
        self._hand_bodies = {b for b in range(model.nbody) if int(model.body_rootid[b]) == root}
        self._broken = False
        # views into data.warning, fetched once: indexing it anew costs ~1 us per warning
        self._warnings = [(w, self.data.warning[int(w)]) for w in _BAD_WARNINGS]
        self._warning_counts = self.data.warning.number  # a live view of every warning's count
        self._qpos, self._qvel = self.data.qpos, self.data.qvel  # views, fetched once
        self._bad_warning_ids = tuple(int(w) for w in _BAD_WARNINGS)
        self._peak_contact_n = 0.0
        self._latest: dict[str, Reading] = {}
        self._joints: Reading | None = None  # the encoders' reading, when read every step
        # every sensor in the order they draw noise, the encoders first (key None): each as
        # sampled on schedule and as able to skip (None: read on every step / take every sample)
        self._order: tuple[
            tuple[str | None, Any, ScheduledSensor | None, SkippableSensor | None], ...
        ] = (
            (None, joint_sensor, _scheduled(joint_sensor), _skipper(joint_sensor)),
            *((s.name, s, _scheduled(s), _skipper(s)) for s in self._sensors),
        )
        self._joints_scheduled = self._order[0][2]
        self._q_command = np.zeros(len(self._act_ids))
        ids = self._act_ids.tolist()
        contiguous = bool(ids) and ids == list(range(ids[0], ids[0] + len(ids)))
        self._act_span = slice(ids[0], ids[0] + len(ids)) if contiguous else self._act_ids
        self._ctrl = self.data.ctrl  # a view, fetched once
        self._dt = float(model.opt.timestep)
        mujoco.mj_forward(model, self.data)
        self._sample()
        self._watched = world_built(model, self.data)  # a viewer, when the run has one

    @property
    def sensors(self) -> tuple[SimSensor, ...]:
        """The sensors besides the encoders, in their given order."""
        return self._sensors

    # -- Plant protocol ---------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulation time, s."""
        return float(self.data.time)

    @property
    def dt(self) -> float:
        """Seconds one :meth:`step` advances: the physics step (the protocol's base period)."""
        return self.physics_dt

    @property
    def physics_dt(self) -> float:
        """Physics time step, s."""
        return float(self.model.opt.timestep)

    def read(self) -> Observation:
        """The latest readings as the devices report them."""
        t = self.time
        js, latest = self._joints_scheduled, self._latest
        joints = self._joints if js is None else js.deliver(t)
        assert isinstance(joints, JointState)
        return Observation(
            t=t,
            joints=joints,
            q_command=self._q_command.copy(),
            readings={
                key: latest[key] if sch is None else sch.deliver(t)
                for key, _, sch, _ in self._order[1:]
                if key is not None
            },
        )

    def write(self, command: Command) -> None:
        """Set the position targets; a non-finite target is refused (it would zero every servo)."""
        q = np.asarray(command.q_target, dtype=float)
        if q.shape != self._q_command.shape or not np.all(np.isfinite(q)):
            raise SimulationFailure(
                f"refused a malformed command {q!r}; the safety layer must hold"
            )
        self._ctrl[self._act_span] = q  # a slice when the actuators are contiguous
        self._q_command = q.copy()

    def step(self, n_steps: int = 1) -> None:
        """Advance physics; raise SimulationFailure on divergence or a MuJoCo warning.

        Nobody reads the plant before the last of the ``n_steps``, so a sample that a later
        one of the same sensor replaces by then is not made (a skippable sensor's noise is
        still drawn: the readings and every draw are those of sampling it).
        """
        m, d = self.model, self.data
        t_read = float(d.time) + n_steps * self.physics_dt
        for _ in range(n_steps):
            mujoco.mj_step(m, d)
            self._check_health()
            self._check_crush()
            self._sample(t_read)
        if self._watched is not None:
            self._watched()

    # -- scenario actions (simulation only) ----------------------------------------------------
    def set_joint_positions(self, q: FloatArray) -> None:
        """Teleport the robot joints and their targets to ``q`` (trial set-up only)."""
        q = np.asarray(q, dtype=float)
        jnt = self.model.actuator_trnid[self._act_ids, 0]
        self.data.qpos[self.model.jnt_qposadr[jnt]] = q
        self.data.qvel[self.model.jnt_dofadr[jnt]] = 0.0
        self.data.ctrl[self._act_ids] = q
        self._q_command = q.copy()
        mujoco.mj_forward(self.model, self.data)
        reset = getattr(self._joint_sensor, "reset", None)
        if callable(reset):  # the encoders' sample of the old posture would stand until the next
            reset()
        self._sample()

    def release_object(self) -> None:
        """Let go of the handover weld (a person letting go of the object)."""
        if self._eq >= 0:
            self.data.eq_active[self._eq] = 0

    def apply_object_wrench(self, wrench_W: FloatArray) -> None:
        """Push the object with an external wrench [f N, tau N m] (world axes, at its centre of
        mass) from now until changed; zeros remove it (a disturbance such as a shove)."""
        w = np.asarray(wrench_W, dtype=float)
        if w.shape != (6,) or not np.all(np.isfinite(w)):
            raise ConfigError(f"wrench_W must be 6 finite numbers [f, tau], got {wrench_W!r}")
        self.data.xfrc_applied[self._obj] = w

    # -- truth ------------------------------------------------------------------------------
    def truth(self) -> Truth:
        """Ground truth now: object pose in the palm frame, contact forces, slip, breakage."""
        m, d = self.model, self.data
        X_WP = make(d.xmat[self._palm].reshape(3, 3), d.xpos[self._palm])
        X_WO = make(d.xmat[self._obj].reshape(3, 3), d.xpos[self._obj])
        R_PW = X_WP[:3, :3].T
        forces = {f: np.zeros(3) for f in self._finger_geoms}
        slip = dict.fromkeys(self._finger_geoms, 0.0)
        touching = dict.fromkeys(self._finger_geoms, False)
        geom_to_finger = {g: f for f, g in self._finger_geoms.items()}
        normal_total = 0.0
        hand_bodies = self._hand_bodies
        c6 = np.zeros(6)
        for i, con, other in self._object_contacts():
            mujoco.mj_contactForce(m, d, i, c6)
            frame = con.frame.reshape(3, 3)
            if int(m.geom_bodyid[other]) in hand_bodies:
                normal_total += float(c6[0])
            finger = geom_to_finger.get(other)
            if finger is None:
                continue
            f_on_geom2_W = frame.T @ c6[:3]
            f_on_finger_W = f_on_geom2_W if other == int(con.geom2) else -f_on_geom2_W
            forces[finger] = forces[finger] + R_PW @ f_on_finger_W
            touching[finger] = True
            v_rel = self._point_velocity(other, con.pos) - self._point_velocity(
                self._obj_geom, con.pos
            )
            n = frame[0]
            slip[finger] = max(slip[finger], float(np.linalg.norm(v_rel - np.dot(v_rel, n) * n)))
        return Truth(
            t=self.time,
            X_WP=X_WP,
            X_PO=invert(X_WP) @ X_WO,
            finger_force_P=forces,
            finger_slip_speed=slip,
            finger_in_contact=touching,
            hand_object_normal_force=normal_total,
            object_broken=self._broken,
            peak_contact_force_n=self._peak_contact_n,
        )

    # -- internals --------------------------------------------------------------------------
    def _point_velocity(self, geom: int, p_W: FloatArray) -> FloatArray:
        v6 = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_GEOM, geom, v6, 0)
        return np.asarray(v6[3:] + np.cross(v6[:3], p_W - self.data.geom_xpos[geom]))

    def _sample(self, t_read: float = -math.inf) -> None:
        """Sample the sensors due now (a scheduled sensor only when its sample is due: it
        would do nothing else, and its reading waits until the plant is read); a sample that
        a later one replaces before ``t_read`` (s), when the plant is read next at the
        earliest, is skipped where the sensor can skip it."""
        d, rng = self.data, self._rng
        t = float(d.time)
        t_due = t + TIME_EPS_S
        dt = self._dt
        for key, s, sch, skipper in self._order:
            if sch is None:
                reading = s.read(d, rng)
                if key is None:
                    self._joints = reading
                else:
                    self._latest[key] = reading
            elif t_due >= sch.next_sample_t:
                if skipper is not None and skipper.superseded(t, t_read, dt):
                    skipper.skip(d, rng)
                else:
                    sch.take(d, rng)

    def _object_contacts(self) -> Iterator[tuple[int, Any, int]]:
        """(index, contact, the other geom) for every active contact touching the object."""
        d = self.data
        for i in range(d.ncon):
            con = d.contact[i]
            g1, g2 = int(con.geom1), int(con.geom2)
            if self._obj_geom in (g1, g2):
                yield i, con, (g2 if g1 == self._obj_geom else g1)

    def _check_crush(self) -> None:
        """Track the largest one-body normal force on the object; mark it broken above its
        limit (the broken state then stays)."""
        limit = self.config.crush_force_n
        if limit is None:
            return
        m, d = self.model, self.data
        per_body: dict[int, float] = {}
        c6 = np.zeros(6)
        for i, _, other in self._object_contacts():
            body = int(m.geom_bodyid[other])
            if body in self._hand_bodies:
                mujoco.mj_contactForce(m, d, i, c6)
                per_body[body] = per_body.get(body, 0.0) + float(c6[0])
        largest = max(per_body.values(), default=0.0)
        self._peak_contact_n = max(self._peak_contact_n, largest)
        self._broken = self._broken or largest > limit

    def _check_health(self) -> None:
        """Raise on a bad MuJoCo warning or a non-finite state (runs after every step: a few
        list operations, cheaper here than numpy's reductions on arrays this small)."""
        d = self.data
        counts = self._warning_counts.tolist()
        if any(counts[i] for i in self._bad_warning_ids):
            for w, stat in self._warnings:
                if stat.number > 0:
                    raise SimulationFailure(
                        f"MuJoCo warning {w.name} at t={d.time:.4f} s "
                        f"(info {stat.lastinfo}); autoreset is disabled"
                    )
        # a NaN or inf anywhere makes the sum non-finite (one sum instead of a test per value)
        if not math.isfinite(sum(self._qpos.tolist()) + sum(self._qvel.tolist())):
            raise SimulationFailure(f"the state became non-finite at t={d.time:.4f} s")
