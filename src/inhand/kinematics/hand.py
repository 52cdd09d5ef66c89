"""A multi-fingered hand's kinematic model as the controller knows it: chains and fingertips.

This is robot knowledge (what the manufacturer publishes), never object knowledge. Robot modules
in ``inhand.models.hands`` build it from their constants. Each finger is a
:class:`~inhand.kinematics.tip_chain.KinematicChain` (``fk`` / ``ik`` of its fingertip frame, the
site ``<finger>_tip`` of every hand's model) and carries its IK solver as data: the Allegro
closed form for FINGER / THUMB fingers, its own solver (e.g. damped least squares) otherwise.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError, ModelError
from inhand.kinematics.chain import SerialChain, holding_torques
from inhand.kinematics.finger_ik import ClosedFormFingerIk
from inhand.kinematics.finger_kind import FingerKind
from inhand.kinematics.tip_chain import (
    ChainIkSolver,
    ChainLimits,
    IkResult,
    KinematicChain,
    tip_pose,
)

__all__ = ["FingerKind", "FingerKinematics", "HandKinematics"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class FingerKinematics(ChainLimits):
    """One finger: its chain from the palm frame {W} and its fingertip sensor geometry.

    Attributes:
        name: finger name (``"index"``, ``"middle"``, ``"ring"``, ``"thumb"``).
        kind: the IK structure.
        chain: the chain from {W} to the distal link frame L.
        joint_indices: positions of this finger's joints in the hand's joint vector.
        tip_center_L: centre of the hemispherical fingertip sensor in L, m, shape (3,).
        tip_radius: radius of the fingertip sensor's dome, m.
        sensor: name of the fingertip force sensor (key in ``Observation.readings``).
        ik_solver: the IK of the fingertip point; None: the closed form of ``kind`` (FINGER,
            THUMB; required for GENERIC).
        link_masses_kg: each link's mass, kg, (dof,); None: not published (no gravity model).
        link_coms_L: each link's centre of mass in its own link frame, m, (dof, 3).
    """

    name: str
    kind: FingerKind
    chain: SerialChain
    joint_indices: tuple[int, ...]
    tip_center_L: FloatArray
    tip_radius: float
    sensor: str
    ik_solver: ChainIkSolver | None = None
    link_masses_kg: FloatArray | None = None
    link_coms_L: FloatArray | None = None

    def __post_init__(self) -> None:
        self._check_joint_indices("finger")
        if (self.link_masses_kg is None) != (self.link_coms_L is None):
            raise ConfigError(
                f"finger {self.name}: give both link masses and their centres or neither"
            )
        if self.link_masses_kg is not None and self.link_coms_L is not None:
            m = np.asarray(self.link_masses_kg, dtype=float)
            c = np.asarray(self.link_coms_L, dtype=float)
            n = self.chain.dof
            if (
                m.shape != (n,)
                or c.shape != (n, 3)
                or not (np.all(np.isfinite(c)) and np.all(m >= 0))
            ):
                raise ConfigError(
                    f"finger {self.name}: link masses must be {n} values >= 0 kg and centres "
                    f"({n}, 3) finite m, got shapes {m.shape} and {c.shape}"
                )
            object.__setattr__(self, "link_masses_kg", m)
            object.__setattr__(self, "link_coms_L", c)
        if self.tip_radius <= 0:
            raise ConfigError(f"finger {self.name}: tip_radius must be > 0, got {self.tip_radius}")
        if self.kind is FingerKind.GENERIC and self.ik_solver is None:
            raise ConfigError(
                f"finger {self.name}: a GENERIC finger has no closed form: give its ik_solver "
                "(e.g. inhand.kinematics.dls_ik.DlsIk())"
            )

    @property
    def solver(self) -> ChainIkSolver:
        """The finger's IK: ``ik_solver``, or the closed form of its kind."""
        return self.ik_solver if self.ik_solver is not None else ClosedFormFingerIk(kind=self.kind)

    @property
    def tip_site(self) -> str:
        """The fingertip frame's site in the hand's model: ``<finger>_tip`` (every hand's)."""
        return f"{self.name}_tip"

    def fk(self, q: ArrayLike) -> FloatArray:
        """X_WT (4x4): the fingertip frame (L's axes at the dome centre) at joints q, rad."""
        return tip_pose(self.chain, np.asarray(self.tip_center_L, dtype=float), q)

    def holding_torques(self, q: ArrayLike, g_W: ArrayLike) -> FloatArray:
        """Joint torques holding this finger still against gravity ``g_W`` (m/s^2, in {W}) at
        joints q, N m; zeros when the finger has no mass model."""
        if self.link_masses_kg is None or self.link_coms_L is None:
            return np.zeros(self.chain.dof)
        return holding_torques(
            self.chain, np.asarray(q, dtype=float), self.link_masses_kg, self.link_coms_L,
            np.asarray(g_W, dtype=float),
        )  # fmt: skip

    def ik(self, p_WT_target: ArrayLike, q0: ArrayLike) -> IkResult:
        """Joint angles placing the dome centre at p_WT_target (m, in {W}), from q0 (rad)."""
        return self.solver(
            self.chain,
            np.asarray(self.tip_center_L, dtype=float),
            np.asarray(p_WT_target, dtype=float),
            np.asarray(q0, dtype=float),
        )


@dataclass(frozen=True, kw_only=True)
class HandKinematics:
    """The whole hand: fingers and the joint vector's layout.

    Attributes:
        name: hand name.
        joint_names: every actuated joint, in the order of the hand's joint vector.
        fingers: the fingers.
        servo_stiffness_nm_per_rad: proportional gain of the joint position servos, N m/rad
            (the fingertip's stiffness follows from it through the Jacobian).
        tip_compliance_m_per_n: compliance of the fingertip pad itself, m/N.
    """

    name: str
    joint_names: tuple[str, ...]
    fingers: tuple[FingerKinematics, ...]
    servo_stiffness_nm_per_rad: float = 10.0
    tip_compliance_m_per_n: float = 1.3e-4

    @property
    def n_joints(self) -> int:
        """Length of the hand's joint vector."""
        return len(self.joint_names)

    @property
    def lower(self) -> FloatArray:
        """Lower joint limits in joint-vector order, rad."""
        return self._in_joint_order(lambda f: f.lower)

    @property
    def upper(self) -> FloatArray:
        """Upper joint limits in joint-vector order, rad."""
        return self._in_joint_order(lambda f: f.upper)

    def _in_joint_order(self, per_finger: Callable[[FingerKinematics], FloatArray]) -> FloatArray:
        out = np.empty(self.n_joints)
        for f in self.fingers:
            out[list(f.joint_indices)] = per_finger(f)
        return out

    def tip_centres(self, q: ArrayLike) -> FloatArray:
        """Every finger's dome centre at the hand's joints q (rad), in {W}, m, shape (m, 3), in
        the fingers' order."""
        q = np.asarray(q, dtype=float)
        return np.array([f.fk(q[list(f.joint_indices)])[:3, 3] for f in self.fingers])

    def holding_torques(self, q: ArrayLike, g_W: ArrayLike) -> FloatArray:
        """Joint torques holding every finger still against gravity ``g_W`` (m/s^2, in {W}) at
        the hand's joints q, N m, in joint-vector order (zeros for a finger without a mass
        model)."""
        q = np.asarray(q, dtype=float)
        out = np.zeros(self.n_joints)
        for f in self.fingers:
            idx = list(f.joint_indices)
            out[idx] = f.holding_torques(q[idx], g_W)
        return out

    def finger(self, name: str) -> FingerKinematics:
        """The finger called ``name``; raises ModelError listing the fingers that exist."""
        for f in self.fingers:
            if f.name == name:
                return f
        raise ModelError(f"hand {self.name} has no finger {name!r}; it has {self.finger_names}")

    @property
    def finger_names(self) -> tuple[str, ...]:
        """Names of the fingers, in order."""
        return tuple(f.name for f in self.fingers)

    @property
    def reach_m(self) -> float:
        """How far from the palm origin any fingertip dome can be, m (an upper bound).

        Per finger: the lengths of its chain's joint offsets (the links at full stretch) plus
        the dome centre's offset in the distal link and the dome's radius; the largest finger's.
        """
        return max(
            sum(float(np.linalg.norm(j.X_PJ[:3, 3])) for j in f.chain.joints)
            + float(np.linalg.norm(f.tip_center_L))
            + f.tip_radius
            for f in self.fingers
        )

    @property
    def chains(self) -> tuple[KinematicChain, ...]:
        """The fingers as the robot's kinematic chains (base frame {W}, tips ``<finger>_tip``)."""
        return self.fingers
