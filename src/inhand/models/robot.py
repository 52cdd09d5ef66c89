"""A robot as one frozen description: its numbers, builder, chains, sensors and postures.

Descriptions are data (as mjlab's entity configs and ManiSkill's registered agents): the
registry (:mod:`inhand.models.registry`) holds one per robot, ``inhand list`` and experiments
read it, and a controller receives only the kinematics part (``kinematics()``: a
kinematics-layer object without MuJoCo), never the builder.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Generic, TypeVar

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError
from inhand.kinematics.tip_chain import KinematicChain

__all__ = [
    "FingerOpening",
    "GraspLayout",
    "RobotDescription",
    "SensorMount",
    "ServoGains",
]

FloatArray = NDArray[np.float64]
K = TypeVar("K", covariant=True)


@dataclass(frozen=True, kw_only=True)
class ServoGains:
    """The joint position servos: tau = kp (q_ref - q) - damping qdot.

    Attributes:
        kp_nm_per_rad: stiffness, N m/rad (> 0).
        damping_nms_per_rad: joint damping plus the servo's velocity gain, N m s/rad (>= 0).
    """

    kp_nm_per_rad: float
    damping_nms_per_rad: float

    def __post_init__(self) -> None:
        check_fields(self, positive=("kp_nm_per_rad",), non_negative=("damping_nms_per_rad",))


@dataclass(frozen=True, kw_only=True)
class SensorMount:
    """Where a sensor sits on the robot.

    Attributes:
        name: the sensor's name (its key in ``Observation.readings``).
        kind: what it is, as ``inhand list`` names sensors (``"fingertip-force"``, ``"wrist-ft"``).
        site: the MuJoCo site it is mounted on (its frame is the sensor frame).
        geom: the colliding geom whose contacts it measures (a contact sensor such as a
            fingertip force sensor); "" for a sensor that senses no geom (a wrist F/T).
    """

    name: str
    kind: str
    site: str
    geom: str = ""


@dataclass(frozen=True, kw_only=True)
class FingerOpening:
    """Where one fingertip waits when the hand opens around a grasp centre c (all in B).

    The tip target is c + lateral_offset_m a_lat + approach_side opening a_app; the finger
    then closes along -approach_side a_app.

    Attributes:
        lateral_offset_m: offset along the layout's lateral axis, m.
        approach_side: +1 (beyond the centre along the approach axis) or -1 (before it).
    """

    lateral_offset_m: float
    approach_side: float

    def __post_init__(self) -> None:
        check_fields(self, finite=("lateral_offset_m",))
        if self.approach_side not in (-1.0, 1.0):
            raise ConfigError(f"approach_side must be +1 or -1, got {self.approach_side}")


@dataclass(frozen=True, kw_only=True)
class GraspLayout:
    """How a hand opens around a grasp centre before it closes (robot knowledge only).

    Attributes:
        lateral_axis_B: unit axis of the fingers' lateral offsets in the base frame B.
        approach_axis_B: unit axis the fingers close along, in B.
        fingers: per finger (every finger of the hand), where it waits.
        pregrasp_pose: the joint vector the open posture is solved from (IK start), rad.
        center_B: where the hand expects an object handed to it, in B, m (an experiment's
            default grasp centre); None: the experiment must be told.
        opening_m: how far from that centre the fingertips wait by default, m (> 0); None:
            the experiment must be told.
    """

    lateral_axis_B: tuple[float, float, float]
    approach_axis_B: tuple[float, float, float]
    fingers: Mapping[str, FingerOpening]
    pregrasp_pose: tuple[float, ...]
    center_B: tuple[float, float, float] | None = None
    opening_m: float | None = None

    def __post_init__(self) -> None:
        for name in ("lateral_axis_B", "approach_axis_B"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != (3,) or not abs(float(np.linalg.norm(a)) - 1.0) < 1e-9:
                raise ConfigError(f"GraspLayout.{name} must be a unit 3-vector, got {a.tolist()}")
        object.__setattr__(self, "fingers", MappingProxyType(dict(self.fingers)))
        object.__setattr__(self, "pregrasp_pose", tuple(float(v) for v in self.pregrasp_pose))
        if self.center_B is not None:
            c = np.asarray(self.center_B, dtype=float)
            if c.shape != (3,) or not np.all(np.isfinite(c)):
                raise ConfigError(f"GraspLayout.center_B must be 3 finite numbers (m), got {c}")
            object.__setattr__(self, "center_B", (float(c[0]), float(c[1]), float(c[2])))
        check_fields(self, positive=("opening_m",))  # None: the experiment must be told

    def tip_target(self, finger: str, center_B: FloatArray, opening_m: float) -> FloatArray:
        """Where ``finger``'s tip waits, m in B, ``opening_m`` from ``center_B`` (m)."""
        o = self.fingers[finger]
        lateral = o.lateral_offset_m * np.asarray(self.lateral_axis_B)
        approach = o.approach_side * opening_m * np.asarray(self.approach_axis_B)
        return np.asarray(center_B + lateral + approach)

    def approach(self, finger: str) -> FloatArray:
        """The direction ``finger`` closes along, in B (unit)."""
        return -self.fingers[finger].approach_side * np.asarray(self.approach_axis_B)


@dataclass(frozen=True, kw_only=True)
class RobotDescription(Generic[K]):
    """One robot, as data.

    Attributes:
        name: registry name (``"allegro"``).
        summary: one line for ``inhand list``.
        source: where its numbers come from (attribution).
        licence: the licence of those numbers.
        build_spec: returns a fresh, uncompiled MjSpec of the robot alone.
        base_body: the body whose frame is the robot's base frame B (chains are in B).
        joint_names: the actuated joints in joint-vector order (as in the model's qpos).
        actuator_names: the position actuator of each joint, same order.
        lower: lower joint limits, rad, joint-vector order.
        upper: upper joint limits, rad (a continuous hinge spans one turn, [-pi, pi]).
        gains: the joint servos: one ServoGains for every joint, or one per joint (an arm's
            stiff drives beside a hand's small servos); :meth:`joint_gains` reads either.
        chains: the kinematic chains (fingers or arms), each with its tip site and IK solver.
        sensors: the sensor mount points.
        open_pose: the default open posture, rad, joint-vector order.
        kinematics: factory of the controller-facing model (HandKinematics for hands).
        grasp: how a hand opens around a grasp centre; None for robots that do not grasp so.
    """

    name: str
    summary: str
    source: str
    licence: str
    build_spec: Callable[[], mujoco.MjSpec]
    base_body: str
    joint_names: tuple[str, ...]
    actuator_names: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    gains: ServoGains | tuple[ServoGains, ...]
    chains: tuple[KinematicChain, ...]
    sensors: tuple[SensorMount, ...]
    open_pose: tuple[float, ...]
    kinematics: Callable[[], K]
    grasp: GraspLayout | None = None

    def __post_init__(self) -> None:
        for name in ("lower", "upper", "open_pose"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        _check_text(self)
        _check_joints(self)
        _check_chains(self)
        _check_grasp(self)

    def joint_gains(self, index: int) -> ServoGains:
        """The servo gains of joint ``index`` (joint-vector order)."""
        if isinstance(self.gains, ServoGains):
            return self.gains
        return self.gains[index]

    @property
    def dof(self) -> int:
        """Number of actuated joints."""
        return len(self.joint_names)

    def chain(self, name: str) -> KinematicChain:
        """The chain called ``name``; ConfigError listing the chains that exist."""
        for c in self.chains:
            if c.name == name:
                return c
        raise ConfigError(
            f"robot {self.name} has no chain {name!r}; it has {[c.name for c in self.chains]}"
        )


def _check_text(d: RobotDescription[object]) -> None:
    for name in ("name", "summary", "source", "licence", "base_body"):
        value = getattr(d, name)
        if not isinstance(value, str) or not value.strip():
            raise ConfigError(f"RobotDescription.{name} must be a non-empty string, got {value!r}")
    if "\n" in d.summary or " " in d.name:
        raise ConfigError(
            f"robot {d.name!r}: the name is one word and the summary one line, got {d.summary!r}"
        )


def _check_joints(d: RobotDescription[object]) -> None:
    n = len(d.joint_names)
    if n == 0 or len(set(d.joint_names)) != n:
        raise ConfigError(f"robot {d.name}: joint_names must be unique and non-empty")
    for name in ("actuator_names", "lower", "upper", "open_pose"):
        if len(getattr(d, name)) != n:
            raise ConfigError(
                f"robot {d.name}: {name} has {len(getattr(d, name))} entries, not {n}"
            )
    if not isinstance(d.gains, ServoGains) and (
        len(d.gains) != n or not all(isinstance(g, ServoGains) for g in d.gains)
    ):
        raise ConfigError(f"robot {d.name}: gains must be one ServoGains or {n} of them")
    lo, hi, q = np.array(d.lower), np.array(d.upper), np.array(d.open_pose)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi)):
        raise ConfigError(f"robot {d.name}: need finite lower < upper, got {d.lower}, {d.upper}")
    outside = [j for j, v, a, b in zip(d.joint_names, q, lo, hi, strict=True) if not a <= v <= b]
    if outside:
        raise ConfigError(f"robot {d.name}: open_pose is outside the limits at {outside}")


def _check_chains(d: RobotDescription[object]) -> None:
    names = [c.name for c in d.chains]
    if not names or len(set(names)) != len(names):
        raise ConfigError(f"robot {d.name}: chain names must be unique and non-empty: {names}")
    lo, hi = np.array(d.lower), np.array(d.upper)
    for c in d.chains:
        idx = list(c.joint_indices)
        if not all(0 <= i < d.dof for i in idx):
            raise ConfigError(f"robot {d.name}: chain {c.name} indexes joints {idx} of {d.dof}")
        if not (np.allclose(c.lower, lo[idx]) and np.allclose(c.upper, hi[idx])):
            raise ConfigError(
                f"robot {d.name}: chain {c.name}'s limits {c.lower.tolist()}..{c.upper.tolist()} "
                f"differ from the robot's {lo[idx].tolist()}..{hi[idx].tolist()}"
            )


def _check_grasp(d: RobotDescription[object]) -> None:
    if d.grasp is None:
        return
    chains = {c.name for c in d.chains}
    if set(d.grasp.fingers) != chains:
        raise ConfigError(
            f"robot {d.name}: the grasp layout names {sorted(d.grasp.fingers)}, the chains are "
            f"{sorted(chains)}"
        )
    if len(d.grasp.pregrasp_pose) != d.dof:
        raise ConfigError(
            f"robot {d.name}: pregrasp_pose has {len(d.grasp.pregrasp_pose)} entries, not {d.dof}"
        )
