"""The fingertips moved as one rigid body with nothing held: s3's yarn experiment (Sec. III.B.1).

s3 validates its rigid contact model (Sec. II.B, Eq. 3) by tying a soft yarn to the fingertips
and moving them along a square: the yarn carries no load, so the fingertips move in free space,
and the rigidity constraint R(x) v = 0 on their velocities keeps every pairwise distance of the
contact graph, which the Total Relative Deviation (TRD, Sec. III.B.1) measures. Here every
fingertip centre follows the same translation of the path, v_i = u (R(x) v = 0 for any
translation), through the penetration IK with no penetration
(:func:`~inhand.kinematics.penetration_ik.solve_penetration_ik`) and the hand's gravity holding
torques over kp, as :class:`~inhand.control.rigidity.RigidityController` commands its
fingertips.

Phases: ``"hold"`` moves the fingertips from where they are to the task's shape over
``shape_s`` and rests ``hold_s``; ``"track"`` runs the path; DONE at its end. The TRD is of the
measured tip centres (encoders and FK) against their distances when the path starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields
from inhand.control.interface import Command, ControlStatus, Observation, Status, Task, fault_hold
from inhand.errors import ConfigError
from inhand.kinematics.hand import HandKinematics
from inhand.kinematics.penetration_ik import PenetrationIkConfig, solve_penetration_ik
from inhand.spatial.polyline import PathReference
from inhand.spatial.rigidity import complete_graph, edge_lengths, total_relative_deviation_pct

__all__ = ["RigidTipPath", "RigidTipPathConfig", "TipPathTask"]

FloatArray = NDArray[np.float64]

_PHASE_INDEX = {"hold": 4.0, "track": 5.0}
"""The phases' indices as :class:`~inhand.control.rigidity.RigidityController` numbers them
(the rigidity metrics read the tracking rows by ``phase_index`` 5)."""


@dataclass(frozen=True, kw_only=True)
class RigidTipPathConfig:
    """The free-space fingertip motion.

    Attributes:
        rate_hz: control rate, Hz (s3's hand: 50 Hz as the rigidity controller).
        shape_s: time to move the fingertips from where they are to the task's shape, s.
        hold_s: rest at the shape before the path starts, s.
        gravity_feedforward: add the hand's gravity holding torques over kp to the command (a
            kp servo sags by tau_g / kp otherwise).
        ik: the penetration IK (SLSQP) settings.
    """

    rate_hz: float = 50.0
    shape_s: float = 1.0
    hold_s: float = 1.0
    gravity_feedforward: bool = True
    ik: PenetrationIkConfig = field(default_factory=PenetrationIkConfig)

    def __post_init__(self) -> None:
        check_fields(self, positive=("rate_hz", "shape_s"), non_negative=("hold_s",))

    @property
    def dt(self) -> float:
        """Control period, s."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True, kw_only=True)
class TipPathTask(Task):
    """Take the fingertips to a shape, then move the shape along a path.

    Attributes:
        shape_B: per finger (the hand's order), its tip centre's place in the shape, m, in the
            hand's base frame B, shape (m, 3).
        path_B: the shape's offsets along the path, m, in B, shape (n, 3), from the first
            (usually zeros).
        speed_m_s: the path's speed, m/s.
        dwell_s: rest at each waypoint, s.
        g_B: gravity in B, m/s^2 (the hand's mounting), for the holding torques.
    """

    shape_B: FloatArray
    path_B: FloatArray
    speed_m_s: float
    dwell_s: float = 0.0
    g_B: FloatArray = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))

    def __post_init__(self) -> None:
        shape = _finite("shape_B", self.shape_B)
        path = _finite("path_B", self.path_B)
        if shape.ndim != 2 or shape.shape[1] != 3 or path.ndim != 2 or path.shape[1] != 3:
            raise ConfigError(f"shape_B and path_B must be (m, 3) and (n, 3), got "
                              f"{shape.shape}, {path.shape}")  # fmt: skip
        object.__setattr__(self, "shape_B", shape)
        object.__setattr__(self, "path_B", path)
        object.__setattr__(self, "g_B", _finite("g_B", self.g_B).reshape(3))
        PathReference(path, self.speed_m_s, self.dwell_s)  # checks speed, dwell, waypoints


def _finite(name: str, value: ArrayLike) -> FloatArray:
    a = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be finite, got {value!r}")
    return a


class RigidTipPath:
    """The fingertips as one rigid body along a path, nothing held (module docstring).

    Args:
        config: the motion's settings.
        hand: the hand's kinematic model (its fingers' FK, mass model and servo stiffness).
    """

    def __init__(self, config: RigidTipPathConfig, hand: HandKinematics) -> None:
        self.config = config
        self.hand = hand
        self._graph = complete_graph(len(hand.fingers))
        self._task: TipPathTask | None = None
        self._path: PathReference | None = None
        self._q_cmd = np.zeros(hand.n_joints)
        self._start = np.zeros((len(hand.fingers), 3))
        self._t0 = math.nan
        self._d0: FloatArray | None = None

    def reset(self, observation: Observation, task: Task) -> None:
        """Start from the command the hand holds; the path after the shape and the rest."""
        if not isinstance(task, TipPathTask):
            raise ConfigError(f"RigidTipPath needs a TipPathTask, got {type(task).__name__}")
        if task.shape_B.shape[0] != len(self.hand.fingers):
            raise ConfigError(f"the shape has {task.shape_B.shape[0]} tips for a hand of "
                              f"{len(self.hand.fingers)} fingers")  # fmt: skip
        self._task = task
        self._path = PathReference(task.path_B, task.speed_m_s, task.dwell_s)
        self._q_cmd = np.asarray(observation.q_command, dtype=float).copy()
        self._start = self.hand.tip_centres(self._q_cmd)
        self._t0, self._d0 = math.nan, None

    @property
    def path_duration_s(self) -> float:
        """The path's own duration, s (0 before reset)."""
        return 0.0 if self._path is None else self._path.duration_s

    def step(self, observation: Observation) -> tuple[Command, ControlStatus]:
        """One tick: the shape's targets at this time, the IK, the gravity feed-forward."""
        task, path, cfg = self._task, self._path, self.config
        if task is None or path is None:
            return fault_hold(observation, "step before reset")
        t = observation.t
        if not math.isfinite(self._t0):
            self._t0 = t
        since = t - self._t0 - cfg.shape_s - cfg.hold_s  # time on the path
        measured = self.hand.tip_centres(np.asarray(observation.joints.q, dtype=float))
        if since < 0.0:
            a = min(1.0, (t - self._t0) / cfg.shape_s)
            targets = (1.0 - a) * self._start + a * task.shape_B
            phase = "hold"
        else:
            if self._d0 is None:
                self._d0 = edge_lengths(measured, self._graph)
            offset, _ = path.at(since)
            targets = task.shape_B + (offset - path.waypoints[0])
            phase = "track"
        self._solve(targets)
        trd = 0.0 if self._d0 is None else total_relative_deviation_pct(
            edge_lengths(measured, self._graph), self._d0)  # fmt: skip
        tel: dict[str, float | FloatArray] = {
            "phase_index": _PHASE_INDEX[phase],
            "trd_pct": float(trd),
            "tip_centroid_B": measured.mean(axis=0),
            "tracking_error_m": float(np.max(np.linalg.norm(measured - targets, axis=1))),
        }
        done = phase == "track" and since >= path.duration_s
        status = ControlStatus(
            code=Status.DONE if done else Status.OK,
            reason="path done" if done else phase,
            telemetry=tel,
        )
        return Command(q_target=self._target(task)), status

    def _solve(self, targets: FloatArray) -> None:
        goal = {f.name: targets[i] for i, f in enumerate(self.hand.fingers)}
        result = solve_penetration_ik(self.hand, goal, self._q_cmd, self.config.ik)
        if np.all(np.isfinite(result.q)):
            self._q_cmd = np.asarray(result.q, dtype=float)

    def _target(self, task: TipPathTask) -> FloatArray:
        """The joint targets: the IK's, plus the gravity holding torques over kp."""
        q = self._q_cmd.copy()
        if self.config.gravity_feedforward:
            q += self.hand.holding_torques(q, task.g_B) / self.hand.servo_stiffness_nm_per_rad
        return q
