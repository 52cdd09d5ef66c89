"""A planar 2R arm (:class:`~inhand.kinematics.planar_arm.PlanarArm`) as a robot chain.

The chain runs in the robot's base frame B, whose x-y plane is the arm's plane frame {W} (so
B's x, y are {W}'s; B sits in the motion plane): the shoulder hinge about z at ``base_W``, the
elbow hinge about z ``l1_m`` along link 1, and the tip T (the hand centre, the hand frame H of
s5 Eq. 8) ``l2_m`` along link 2 with link 2's orientation. Its IK is the arm's closed form
(:func:`~inhand.kinematics.planar_arm.planar_arm_ik`, law of cosines).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.errors import ConfigError
from inhand.kinematics.chain import RevoluteJoint, SerialChain
from inhand.kinematics.planar_arm import PlanarArm, planar_arm_ik
from inhand.kinematics.tip_chain import IkResult, TipChain

__all__ = ["PlanarArmIk", "planar_arm_chain"]

FloatArray = NDArray[np.float64]
_Z = np.array([0.0, 0.0, 1.0])


def _wrap(a: FloatArray) -> FloatArray:
    return np.asarray((a + math.pi) % (2.0 * math.pi) - math.pi)


@dataclass(frozen=True, kw_only=True)
class PlanarArmIk:
    """The closed-form IK of a planar 2R arm's hand centre, as a chain IK solver.

    Of the two elbow branches it takes a reachable one nearest q0 (wrapped angles); the
    target's height off the plane (B's z) counts in the position error.

    Attributes:
        arm: the arm (its chain from :func:`planar_arm_chain`).
        tol_m: position error below which the target counts as reachable, m.
    """

    arm: PlanarArm
    tol_m: float = 1e-9

    def __call__(
        self, chain: SerialChain, p_L: FloatArray, p_B_target: FloatArray, q0: FloatArray
    ) -> IkResult:
        """Joint angles (shoulder, elbow; rad) putting the hand centre at p_B_target (m)."""
        if chain.dof != 2 or not np.allclose(p_L, (self.arm.l2_m, 0.0, 0.0)):
            raise ConfigError(
                f"PlanarArmIk solves its own arm's hand centre (p_L = ({self.arm.l2_m}, 0, 0) on "
                f"a 2-joint chain), got p_L {np.asarray(p_L).tolist()} on {chain.dof} joints"
            )
        p = np.asarray(p_B_target, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ConfigError(f"p_B_target must be 3 finite numbers (m), got {p_B_target!r}")
        q_near = np.asarray(q0, dtype=float)
        candidates = [planar_arm_ik(self.arm, p[:2], elbow_sign=s) for s in (1, -1)]
        best = min(
            candidates,
            key=lambda r: (not r.reachable, float(np.sum(np.abs(_wrap(r.q - q_near))))),
        )
        err = math.hypot(best.position_error_m, float(p[2]))
        return IkResult(
            q=best.q, reachable=best.reachable and err < self.tol_m, position_error_m=err
        )


def planar_arm_chain(
    arm: PlanarArm,
    *,
    name: str,
    joint_names: tuple[str, str],
    joint_indices: tuple[int, int],
    tip_site: str,
) -> TipChain:
    """The arm as a TipChain in B with its closed-form IK (module doc for the frames).

    Args:
        arm: the arm's numbers.
        name: chain name.
        joint_names: (shoulder, elbow) joint names in the robot's model.
        joint_indices: their positions in the robot's joint vector.
        tip_site: the hand-centre site in the robot's model.
    """
    X_shoulder = np.eye(4)
    X_shoulder[:2, 3] = arm.base_W
    X_elbow = np.eye(4)
    X_elbow[0, 3] = arm.l1_m
    joints = tuple(
        RevoluteJoint(name=n, X_PJ=X, axis_J=_Z, lower=lo, upper=hi)
        for n, X, lo, hi in zip(
            joint_names, (X_shoulder, X_elbow), arm.lower, arm.upper, strict=True
        )
    )
    return TipChain(
        name=name,
        chain=SerialChain(name=name, joints=joints),
        joint_indices=joint_indices,
        tip_site=tip_site,
        p_LT=np.array([arm.l2_m, 0.0, 0.0]),
        solver=PlanarArmIk(arm=arm),
    )
