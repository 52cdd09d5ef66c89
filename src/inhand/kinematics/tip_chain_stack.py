"""The tip kinematics of several :class:`~inhand.kinematics.tip_chain.TipChain` at once, stacked.

Forward kinematics and the geometric tip Jacobian of every chain in a handful of array
operations, for per-tick use (:class:`~inhand.kinematics.chain_pose_ik.ChainPoseIk`); the same
link frames as :func:`~inhand.kinematics.chain.joint_frames`, the same tip pose as
``TipChain.fk``. Frames: B the robot base frame (every chain's base), L_i the link frame after
joint i, T the tip frame (L's orientation, origin p_LT). No MuJoCo.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError
from inhand.kinematics.tip_chain import TipChain
from inhand.spatial.rotations import skew

__all__ = ["TipChainStack", "tip_jacobian"]

FloatArray = NDArray[np.float64]

_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[0, 1, 2] = _LEVI_CIVITA[1, 2, 0] = _LEVI_CIVITA[2, 0, 1] = 1.0
_LEVI_CIVITA[0, 2, 1] = _LEVI_CIVITA[2, 1, 0] = _LEVI_CIVITA[1, 0, 2] = -1.0


def tip_jacobian(chain: TipChain, q: ArrayLike) -> FloatArray:
    """Geometric Jacobian of the tip frame T in the robot base frame B, shape (6, dof).

    Rows 0-2: the velocity of T's origin in B (m/s per rad/s); rows 3-5: T's angular velocity
    in B (rad/s per rad/s). Column i is [a_i x (p_BT - o_i), a_i], a_i the axis and o_i the
    origin of revolute joint i in B, read from the link frames X_BLi (those of
    :func:`~inhand.kinematics.chain.joint_frames`: joint i turns about a_i through o_i).

    Args:
        chain: the chain and its tip point p_LT.
        q: the chain's joint angles, rad, shape (dof,).
    """
    v = np.asarray(q, dtype=float)
    if v.shape != (chain.chain.dof,) or not np.all(np.isfinite(v)):
        raise ConfigError(
            f"chain {chain.name}: q must be {chain.chain.dof} finite numbers (rad), got {q!r}"
        )
    return TipChainStack((chain,)).poses_and_jacobians(v[None])[1][0]


class TipChainStack:
    """Several chains' tip kinematics as stacked arrays, so that one array operation serves every
    chain (numpy's cost on arrays this small is per operation, not per number).

    Slot i < d of the stack is joint i of every chain (a chain shorter than d is padded with
    fixed joints: identity transform, zero axis, so a zero Jacobian column); slot d is the fixed
    step from the last link L to the tip T.

    Attributes:
        d: the largest dof of the chains (the stack's joint slots).
    """

    def __init__(self, chains: Sequence[TipChain]) -> None:
        """Precompute each joint's Rodrigues terms and the fixed transforms (chains: non-empty)."""
        n, d = len(chains), max(c.chain.dof for c in chains)
        self.d = d
        # X_PJ R_J(q) = R_PJ (I + K^2) + sin q R_PJ K - cos q R_PJ K^2 (Rodrigues, K = [a_J]x):
        # the 3 x 3 block is terms (9 x 3) @ (sin q, cos q, 1)
        self._local0 = np.tile(np.eye(4), (d + 1, n, 1, 1))  # (d + 1, n, 4, 4): X_PJ, X_LT
        terms = np.zeros((d, n, 3, 3, 3))  # (slot, chain, row, col, [sin, cos, 1])
        terms[..., 2] = np.eye(3)
        self._axes_J = np.zeros((d, n, 3, 1))
        for k, c in enumerate(chains):
            for i, joint in enumerate(c.chain.joints):
                R, K = joint.X_PJ[:3, :3], skew(joint.axis_J)
                self._local0[i, k] = joint.X_PJ
                terms[i, k] = np.stack([R @ K, -(R @ K @ K), R + R @ K @ K], axis=-1)
                self._axes_J[i, k, :, 0] = joint.axis_J
            self._local0[d, k, :3, 3] = c.p_LT
        self._terms = terms.reshape(d, n, 9, 3)
        self._sin_cos_1 = np.ones((d, n, 3, 1))

    def poses_and_jacobians(
        self, q: FloatArray, rotation_weight: float = 1.0
    ) -> tuple[FloatArray, FloatArray]:
        """Tip poses X_BT (n, 4, 4) and their Jacobians (n, 6, d) as :func:`tip_jacobian`'s.

        Args:
            q: the chains' joint angles, rad, shape (n, d), finite (a padded slot's value is
                unused).
            rotation_weight: factor on the Jacobians' rows 3-5 (a weighted pose task's), m/rad.
        """
        d = self.d
        v = self._sin_cos_1.copy()
        np.sin(q.T, out=v[..., 0, 0])
        np.cos(q.T, out=v[..., 1, 0])
        F = self._local0.copy()  # becomes X_BLi (slots 0..d-1) and X_BT (slot d)
        F[:d, :, :3, :3] = (self._terms @ v).reshape(d, -1, 3, 3)  # X_PiLi
        offset = 1  # prefix products by doubling: X_BLi = X_PL0 X_L0L1 ... X_Li-1Li
        while offset <= d:
            F[offset:] = F[:-offset] @ F[offset:]
            offset *= 2
        a = (F[:d, :, :3, :3] @ self._axes_J)[..., 0]  # (d, n, 3): a_i in B
        r = F[d, :, :3, 3] - F[:d, :, :3, 3]  # (d, n, 3): p_BT - o_i
        J = np.empty((q.shape[0], 6, d))
        np.einsum("ijk,dnj,dnk->nid", _LEVI_CIVITA, a, r, out=J[:, :3])  # a_i x (p_BT - o_i)
        np.multiply(a.transpose(1, 2, 0), rotation_weight, out=J[:, 3:])
        return F[d], J
