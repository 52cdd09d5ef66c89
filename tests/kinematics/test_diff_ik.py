"""Differential IK with mink on the Allegro's own kinematic model."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError, ModelError
from inhand.kinematics.diff_ik import solve_sites_ik
from inhand.models.hands.allegro import (
    PREGRASP_POSE,
    TIP_SITE_NAMES,
    allegro_kinematics,
    allegro_robot_model,
)

MODEL = allegro_robot_model()
HAND = allegro_kinematics()


def _site_positions(q: np.ndarray) -> dict[str, np.ndarray]:
    data = mujoco.MjData(MODEL)
    data.qpos[:] = q
    mujoco.mj_kinematics(MODEL, data)
    return {s: data.site(s).xpos.copy() for s in TIP_SITE_NAMES}


def test_converges_on_reachable_fingertip_targets() -> None:
    rng = np.random.default_rng(20)
    for _ in range(10):
        q = rng.uniform(HAND.lower, HAND.upper)
        targets = _site_positions(q)
        q0 = np.clip(q + rng.normal(0.0, 0.2, 16), HAND.lower, HAND.upper)
        r = solve_sites_ik(MODEL, q0, targets)
        assert r.converged and r.position_error_m < 1e-5 and 1 <= r.iterations <= 50
        assert np.all(r.q >= HAND.lower - 1e-9) and np.all(r.q <= HAND.upper + 1e-9)
        reached = _site_positions(r.q)
        for s in TIP_SITE_NAMES:
            assert np.linalg.norm(reached[s] - targets[s]) < 1e-5


def test_a_subset_of_sites_leaves_the_others_free() -> None:
    target = _site_positions(PREGRASP_POSE)["middle_tip"] + [0.005, 0.0, -0.005]
    r = solve_sites_ik(MODEL, PREGRASP_POSE, {"middle_tip": target})
    assert r.converged
    np.testing.assert_allclose(r.q[:4], PREGRASP_POSE[:4], atol=1e-6)  # index untouched


def test_already_at_the_targets_takes_no_iteration() -> None:
    r = solve_sites_ik(MODEL, PREGRASP_POSE, _site_positions(PREGRASP_POSE))
    assert r.converged and r.iterations == 0
    np.testing.assert_array_equal(r.q, PREGRASP_POSE)


def test_unreachable_targets_stay_inside_the_limits() -> None:
    r = solve_sites_ik(MODEL, PREGRASP_POSE, {"index_tip": [0.3, 0.0, 0.0]}, iterations=30)
    assert not r.converged and r.position_error_m > 0.1 and r.iterations == 30
    assert np.all(np.isfinite(r.q))
    assert np.all(r.q >= HAND.lower - 1e-9) and np.all(r.q <= HAND.upper + 1e-9)


def test_unknown_site_lists_the_sites_that_exist() -> None:
    with pytest.raises(ModelError, match=r"pinky_tip.*index_tip"):
        solve_sites_ik(MODEL, PREGRASP_POSE, {"pinky_tip": [0.0, 0.0, 0.1]})


@pytest.mark.parametrize(
    ("q0", "targets", "kwargs"),
    [
        (np.zeros(15), {"index_tip": [0, 0, 0.1]}, {}),
        (np.full(16, math.nan), {"index_tip": [0, 0, 0.1]}, {}),
        (np.zeros(16), {"index_tip": [0, 0]}, {}),
        (np.zeros(16), {"index_tip": [0, 0, math.inf]}, {}),
        (np.zeros(16), {}, {}),
        (np.zeros(16), {"index_tip": [0, 0, 0.1]}, {"iterations": 0}),
        (np.zeros(16), {"index_tip": [0, 0, 0.1]}, {"tol_m": -1.0}),
    ],
)
def test_malformed_input_raises_config_error(q0: np.ndarray, targets: dict, kwargs: dict) -> None:
    with pytest.raises(ConfigError):
        solve_sites_ik(MODEL, q0, targets, **kwargs)
