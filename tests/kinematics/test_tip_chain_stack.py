"""Stacked tip kinematics: the tip Jacobian vs finite differences of the chain FK and MuJoCo."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.kinematics.chain import SerialChain
from inhand.kinematics.tip_chain import TipChain
from inhand.kinematics.tip_chain_stack import TipChainStack, tip_jacobian
from inhand.models.arms.kuka_pair import arm_chains, build_kuka_pair
from inhand.spatial.rotations import so3_log

CHAINS = arm_chains()


def _fd_jacobian(chain: TipChain, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of chain.fk: [dp / dq; omega / dq], omega from log(R+ R-^T)."""
    J = np.empty((6, chain.chain.dof))
    for i in range(chain.chain.dof):
        dq = np.zeros(chain.chain.dof)
        dq[i] = h
        X_plus, X_minus = chain.fk(q + dq), chain.fk(q - dq)
        J[:3, i] = (X_plus[:3, 3] - X_minus[:3, 3]) / (2 * h)
        J[3:, i] = so3_log(X_plus[:3, :3] @ X_minus[:3, :3].T) / (2 * h)
    return J


def test_tip_jacobian_matches_finite_differences_of_the_chain_fk() -> None:
    rng = np.random.default_rng(3)
    for chain in CHAINS:
        for _ in range(10):
            q = rng.uniform(chain.lower, chain.upper)
            J = tip_jacobian(chain, q)
            assert J.shape == (6, 7)
            np.testing.assert_allclose(J, _fd_jacobian(chain, q), atol=1e-8)


def test_tip_jacobian_matches_mujoco_at_the_tip_sites() -> None:
    model = build_kuka_pair().compile()  # its world frame is the robot base frame B
    data = mujoco.MjData(model)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    rng = np.random.default_rng(4)
    for _ in range(10):
        data.qpos[:] = rng.uniform(model.jnt_range[:, 0], model.jnt_range[:, 1])
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        for chain in CHAINS:
            mujoco.mj_jacSite(model, data, jacp, jacr, model.site(chain.tip_site).id)
            idx = list(chain.joint_indices)
            J = tip_jacobian(chain, data.qpos[idx])
            np.testing.assert_allclose(J, np.vstack([jacp, jacr])[:, idx], atol=1e-12)


def test_a_shorter_chain_is_padded_with_fixed_joints() -> None:
    arm1, arm2 = CHAINS
    short = TipChain(
        name="arm1_short",
        chain=SerialChain(name="arm1_short", joints=arm1.chain.joints[:5]),
        joint_indices=arm1.joint_indices[:5],
        tip_site="none",
        p_LT=np.array([0.01, -0.02, 0.1]),
        solver=arm1.solver,
    )
    stack = TipChainStack((short, arm2))
    q = np.array([[0.3, -0.4, 0.5, -0.6, 0.7, 123.0, -45.0], [0.1, 0.2, 0.3, -0.4, 0.5, 0.6, 0.7]])
    X_BT, J = stack.poses_and_jacobians(q, 0.5)  # the short chain's last two slots: unused
    np.testing.assert_allclose(X_BT[0], short.fk(q[0, :5]), atol=1e-14)
    np.testing.assert_allclose(X_BT[1], arm2.fk(q[1]), atol=1e-14)
    weight = np.array([1.0, 1.0, 1.0, 0.5, 0.5, 0.5])[:, None]
    np.testing.assert_allclose(J[0, :, :5], weight * tip_jacobian(short, q[0, :5]), atol=1e-14)
    assert np.all(J[0, :, 5:] == 0.0)
    np.testing.assert_allclose(J[1], weight * tip_jacobian(arm2, q[1]), atol=1e-14)


@pytest.mark.parametrize("q", [np.zeros(6), np.full(7, np.nan), [[0.0] * 7]])
def test_a_malformed_q_names_the_chain(q: object) -> None:
    with pytest.raises(ConfigError, match="chain arm1: q must be 7 finite numbers"):
        tip_jacobian(CHAINS[0], q)  # type: ignore[arg-type]
