"""Serial chains: forward kinematics and point Jacobians vs finite differences and MuJoCo."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.kinematics.chain import (
    RevoluteJoint,
    SerialChain,
    forward_kinematics,
    joint_frames,
    point_jacobian,
)
from inhand.models.hands.allegro import allegro_kinematics, allegro_robot_model


def _point(chain: SerialChain, q: np.ndarray, p_L: np.ndarray) -> np.ndarray:
    X = forward_kinematics(chain, q)
    return X[:3, :3] @ p_L + X[:3, 3]


def test_point_jacobian_matches_finite_differences() -> None:
    rng = np.random.default_rng(1)
    h = 1e-6
    for f in allegro_kinematics().fingers:
        for _ in range(20):
            q = rng.uniform(f.chain.lower, f.chain.upper)
            p_L = f.tip_center_L + rng.normal(0.0, 0.01, 3)
            J = point_jacobian(f.chain, q, p_L)
            assert J.shape == (3, 4)
            for i in range(4):
                dq = np.zeros(4)
                dq[i] = h
                fd = (_point(f.chain, q + dq, p_L) - _point(f.chain, q - dq, p_L)) / (2 * h)
                np.testing.assert_allclose(J[:, i], fd, atol=1e-8)


def test_point_jacobian_matches_mujoco_mj_jac_at_the_tip_sites() -> None:
    model = allegro_robot_model()
    data = mujoco.MjData(model)
    hand = allegro_kinematics()
    rng = np.random.default_rng(2)
    jacp = np.zeros((3, model.nv))
    for _ in range(20):
        data.qpos[:] = rng.uniform(hand.lower, hand.upper)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        for f in hand.fingers:
            site = data.site(f"{f.name}_tip")
            mujoco.mj_jac(model, data, jacp, None, site.xpos, model.site(site.id).bodyid[0])
            idx = list(f.joint_indices)
            J = point_jacobian(f.chain, data.qpos[idx], f.tip_center_L)
            np.testing.assert_allclose(J, jacp[:, idx], atol=1e-12)
            others = np.delete(jacp, idx, axis=1)
            assert np.all(others == 0.0)  # a fingertip moves with its own finger only


def test_joint_frames_end_in_the_forward_kinematics() -> None:
    f = allegro_kinematics().finger("thumb")
    q = np.array([0.5, 0.2, 0.3, 0.4])
    frames = joint_frames(f.chain, q)
    assert len(frames) == 4
    np.testing.assert_allclose(frames[-1], forward_kinematics(f.chain, q), rtol=0, atol=1e-15)
    for X in frames:
        np.testing.assert_allclose(X[:3, :3].T @ X[:3, :3], np.eye(3), atol=1e-12)


def test_bad_inputs_raise_config_error() -> None:
    chain = allegro_kinematics().finger("index").chain
    with pytest.raises(ConfigError, match="4 joints"):
        forward_kinematics(chain, np.zeros(3))
    with pytest.raises(ConfigError, match="lower limit"):
        RevoluteJoint(name="j", X_PJ=np.eye(4), axis_J=np.array([0, 0, 1.0]), lower=1, upper=0)
