"""Gravity holding torques of a chain from its link masses against MuJoCo's qfrc_bias."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from inhand.models.hands import leap
from inhand.models.hands.mount import HandMount


@pytest.mark.parametrize("mount", ["PALM_UP", "SIDEWAYS", "PALM_DOWN"])
def test_leap_finger_holding_torques_match_mujoco(mount: str) -> None:
    m = leap.build_leap_hand(getattr(HandMount, mount)).compile()
    d = mujoco.MjData(m)
    hand = leap.leap_kinematics()
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(getattr(HandMount, mount).quat_wxyz))
    g_B = R.reshape(3, 3).T @ m.opt.gravity
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(50):
        q = rng.uniform(hand.lower, hand.upper)
        d.qpos[:] = q
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        for f in hand.fingers:
            idx = list(f.joint_indices)
            ours = f.holding_torques(q[idx], g_B)
            worst = max(worst, float(np.max(np.abs(ours - d.qfrc_bias[idx]))))
        whole = hand.holding_torques(q, g_B)  # the hand's, in joint-vector order
        worst = max(worst, float(np.max(np.abs(whole - d.qfrc_bias[: hand.n_joints]))))
    assert worst < 1e-9  # N m; the largest holding torques are ~0.05 N m
    assert np.max(np.abs(d.qfrc_bias)) > 1e-3  # and they are not trivially zero


def test_a_finger_without_a_mass_model_needs_no_torque() -> None:
    from inhand.models.hands import allegro

    f = allegro.allegro_kinematics().fingers[0]
    assert np.all(f.holding_torques(np.zeros(4), [0.0, 0.0, -9.81]) == 0.0)


def test_the_hands_tip_centres_are_its_fingers_dome_centres() -> None:
    hand = leap.leap_kinematics()
    q = 0.5 * (hand.lower + hand.upper)
    want = [f.fk(q[list(f.joint_indices)])[:3, 3] for f in hand.fingers]
    np.testing.assert_array_equal(hand.tip_centres(q), want)
