"""A robot's kinematic chain from its base frame B to a tip frame T, with its IK solver as data.

Every chain of every robot (a finger of a hand, an arm) offers the same two functions,
``fk(q_chain) -> X_BT`` and ``ik(p_BT_target, q0) -> IkResult``; what solves the IK (a closed
form where the robot has one, damped least squares otherwise) is a field, not a type. The tip
frame T has the last link frame L's orientation and its origin at the point ``p_LT`` of L; in the
robot's MuJoCo model it is the site named ``tip_site``. No MuJoCo here: this is what a
controller may hold.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError
from inhand.kinematics.chain import SerialChain, forward_kinematics

__all__ = ["ChainIkSolver", "ChainLimits", "IkResult", "KinematicChain", "TipChain", "tip_pose"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class IkResult:
    """The result of one IK solve.

    Attributes:
        q: the chain's joint angles, rad, shape (dof,): finite and inside the limits.
        reachable: True when ``q`` places the point within the solver's tolerance of the target.
        position_error_m: distance from the placed point to the target, m.
        orientation_error_rad: in-plane angle by which L's z axis misses an orientation target
            (the Allegro closed form, :func:`~inhand.kinematics.finger_ik.solve_finger_ik`), rad;
            0 without one.
    """

    q: FloatArray
    reachable: bool
    position_error_m: float
    orientation_error_rad: float = 0.0


class ChainIkSolver(Protocol):
    """Position IK of a chain point: joint angles placing p_L (in the last link L) at a target.

    Args (of the call):
        chain: the chain, from its base frame B.
        p_L: the point in L, m, shape (3,).
        p_B_target: its target in B, m, shape (3,).
        q0: the chain's current joint angles, rad, shape (dof,) (the start, or the branch to
            stay near).
    """

    def __call__(
        self, chain: SerialChain, p_L: FloatArray, p_B_target: FloatArray, q0: FloatArray
    ) -> IkResult: ...


class KinematicChain(Protocol):
    """What every chain of a robot exposes (a finger's FingerKinematics, an arm's TipChain).

    ``joint_indices`` place the chain's joints in the robot's joint vector; ``tip_site`` names
    the tip frame T in the robot's model.
    """

    @property
    def name(self) -> str: ...

    @property
    def joint_indices(self) -> tuple[int, ...]: ...

    @property
    def tip_site(self) -> str: ...

    @property
    def lower(self) -> FloatArray: ...

    @property
    def upper(self) -> FloatArray: ...

    def fk(self, q: ArrayLike) -> FloatArray: ...

    def ik(self, p_BT_target: ArrayLike, q0: ArrayLike) -> IkResult: ...


def tip_pose(chain: SerialChain, p_LT: FloatArray, q: ArrayLike) -> FloatArray:
    """X_BT (4x4): the last link frame's pose in B with its origin moved to p_LT (m)."""
    X = forward_kinematics(chain, np.asarray(q, dtype=float))
    X[:3, 3] = X[:3, :3] @ p_LT + X[:3, 3]
    return X


class ChainLimits:
    """What every robot chain with a ``chain`` and its ``joint_indices`` derives from them: the
    joint limits and the check that the indices cover the chain's joints (mixed into
    :class:`TipChain` and the fingers of :class:`~inhand.kinematics.hand.HandKinematics`)."""

    name: str
    chain: SerialChain
    joint_indices: tuple[int, ...]

    def _check_joint_indices(self, what: str) -> None:
        """ConfigError unless there is one joint index per joint of the chain."""
        if len(self.joint_indices) != self.chain.dof:
            raise ConfigError(
                f"{what} {self.name}: {len(self.joint_indices)} joint indices for a chain of "
                f"{self.chain.dof} joints"
            )

    @property
    def lower(self) -> FloatArray:
        """Lower joint limits, rad, shape (dof,)."""
        return self.chain.lower

    @property
    def upper(self) -> FloatArray:
        """Upper joint limits, rad, shape (dof,)."""
        return self.chain.upper


@dataclass(frozen=True, kw_only=True)
class TipChain(ChainLimits):
    """A chain with its tip frame and its IK solver (an arm; fingers use FingerKinematics).

    Attributes:
        name: chain name (e.g. ``"arm1"``).
        chain: the joints from the robot's base frame B to the last link frame L.
        joint_indices: positions of the chain's joints in the robot's joint vector.
        tip_site: name of the tip frame T in the robot's model (a MuJoCo site).
        p_LT: origin of T in L, m, shape (3,) (T has L's orientation).
        solver: the IK of the point p_LT (closed form or damped least squares).
    """

    name: str
    chain: SerialChain
    joint_indices: tuple[int, ...]
    tip_site: str
    p_LT: FloatArray
    solver: ChainIkSolver

    def __post_init__(self) -> None:
        p = np.asarray(self.p_LT, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ConfigError(f"chain {self.name}: p_LT must be 3 finite numbers (m), got {p!r}")
        self._check_joint_indices("chain")
        p.setflags(write=False)
        object.__setattr__(self, "p_LT", p)

    def fk(self, q: ArrayLike) -> FloatArray:
        """X_BT (4x4) at the chain's joint angles q (rad, shape (dof,))."""
        return tip_pose(self.chain, self.p_LT, q)

    def ik(self, p_BT_target: ArrayLike, q0: ArrayLike) -> IkResult:
        """Joint angles placing T's origin at p_BT_target (m, in B), starting from q0 (rad)."""
        target = np.asarray(p_BT_target, dtype=float)
        return self.solver(self.chain, self.p_LT, target, np.asarray(q0, dtype=float))
