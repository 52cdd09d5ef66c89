"""The generic chain interface: fk / ik of a tip frame with the IK solver as data (closed form,
planar closed form, damped least squares), and its independence from MuJoCo."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from inhand.errors import ConfigError, ModelError
from inhand.kinematics.chain import forward_kinematics
from inhand.kinematics.dls_ik import DlsIk
from inhand.kinematics.finger_ik import ClosedFormFingerIk, solve_finger_ik
from inhand.kinematics.hand import FingerKind
from inhand.kinematics.planar_arm import PlanarArm, planar_arm_ik, planar_arm_pose
from inhand.kinematics.planar_arm_chain import PlanarArmIk, planar_arm_chain
from inhand.kinematics.tip_chain import TipChain
from inhand.models.hands.allegro import allegro_kinematics

HAND = allegro_kinematics()


def _arm_chain(arm: PlanarArm) -> TipChain:
    return planar_arm_chain(
        arm, name="a", joint_names=("s", "e"), joint_indices=(0, 1), tip_site="a_ft"
    )


def test_finger_fk_is_the_link_frame_moved_to_the_dome_centre() -> None:
    f = HAND.finger("thumb")
    q = np.array([0.6, 0.2, 0.5, 0.4])
    X_WL, X_WT = forward_kinematics(f.chain, q), f.fk(q)
    np.testing.assert_array_equal(X_WT[:3, :3], X_WL[:3, :3])
    np.testing.assert_allclose(X_WT[:3, 3], X_WL[:3, :3] @ f.tip_center_L + X_WL[:3, 3])
    assert f.tip_site == "thumb_tip" and HAND.chains == HAND.fingers


@pytest.mark.parametrize("name", ["index", "thumb"])
def test_finger_ik_is_the_closed_form_by_default(name: str) -> None:
    f, rng = HAND.finger(name), np.random.default_rng(1)
    assert f.ik_solver is None and f.solver == ClosedFormFingerIk(kind=f.kind)
    for _ in range(20):
        q = rng.uniform(f.lower, f.upper)
        q0 = np.clip(q + rng.normal(0.0, 0.2, 4), f.lower, f.upper)
        p = f.fk(q)[:3, 3]
        r, ref = f.ik(p, q0), solve_finger_ik(f, p, f.tip_center_L, q0)
        np.testing.assert_array_equal(r.q, ref.q)
        assert r.reachable and np.linalg.norm(f.fk(r.q)[:3, 3] - p) < 1e-6


def test_a_generic_finger_needs_its_own_solver_and_the_closed_form_refuses_it() -> None:
    f = HAND.finger("index")
    with pytest.raises(ConfigError, match="GENERIC finger has no closed form"):
        dataclasses.replace(f, kind=FingerKind.GENERIC)
    with pytest.raises(ConfigError, match="GENERIC"):
        ClosedFormFingerIk(kind=FingerKind.GENERIC)
    generic = dataclasses.replace(f, kind=FingerKind.GENERIC, ik_solver=DlsIk())
    p = f.fk(np.array([0.1, 0.5, 0.6, 0.4]))[:3, 3]
    r = solve_finger_ik(generic, p, f.tip_center_L, np.array([0.0, 0.4, 0.5, 0.5]))
    assert r.reachable and r.position_error_m < 1e-6 and r.orientation_error_rad == 0.0
    # a kind the chain does not have: the closed form says so
    with pytest.raises(ModelError, match="closed-form IK needs"):
        dataclasses.replace(f, kind=FingerKind.THUMB).ik(p, np.zeros(4))


def test_dls_round_trips_an_allegro_finger_from_a_nearby_start() -> None:
    f, rng, dls = HAND.finger("middle"), np.random.default_rng(2), DlsIk()
    for _ in range(30):
        q = rng.uniform(f.lower, f.upper)
        p = f.fk(q)[:3, 3]
        q0 = np.clip(q + rng.normal(0.0, 0.1, 4), f.lower, f.upper)
        r = dls(f.chain, f.tip_center_L, p, q0)
        assert r.reachable and np.all(r.q >= f.lower) and np.all(r.q <= f.upper)
        assert np.linalg.norm(f.fk(r.q)[:3, 3] - p) == pytest.approx(r.position_error_m)
        assert r.position_error_m < 1e-6


def test_dls_reports_an_unreachable_target_with_its_least_error() -> None:
    f = HAND.finger("index")
    r = DlsIk()(f.chain, f.tip_center_L, np.array([0.0, 0.0, 0.5]), np.zeros(4))
    assert not r.reachable and r.position_error_m > 0.3
    straight = float(np.linalg.norm(f.fk(np.zeros(4))[:3, 3] - [0.0, 0.0, 0.5]))
    assert r.position_error_m <= straight + 1e-9  # no worse than the finger held straight
    assert np.linalg.norm(f.fk(r.q)[:3, 3] - [0.0, 0.0, 0.5]) == r.position_error_m


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"damping_m": 0.0}, "damping_m"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"converged_m": 1e-3, "tol_m": 1e-6}, "converged_m <= tol_m"),
        ({"max_step_rad": 0.0}, "max_step_rad"),
    ],
)
def test_dls_settings_are_validated(kwargs: dict[str, float], needle: str) -> None:
    with pytest.raises(ConfigError, match=needle):
        DlsIk(**kwargs)  # type: ignore[arg-type]


def test_dls_bad_inputs_are_config_errors() -> None:
    f = HAND.finger("index")
    with pytest.raises(ConfigError, match="q0"):
        DlsIk()(f.chain, f.tip_center_L, np.zeros(3), np.zeros(3))
    with pytest.raises(ConfigError, match="p_B_target"):
        DlsIk()(f.chain, f.tip_center_L, np.array([np.nan, 0, 0]), np.zeros(4))


def test_planar_arm_chain_fk_is_eq8_and_its_ik_the_closed_form() -> None:
    arm = PlanarArm(l1_m=0.3, l2_m=0.25, base_W=(-0.25, 0.1))
    chain, rng = _arm_chain(arm), np.random.default_rng(3)
    for _ in range(30):
        q = rng.uniform(-math.pi, math.pi, 2)
        X = chain.fk(q)
        x, y, theta = planar_arm_pose(arm, q)
        np.testing.assert_allclose(X[:3, 3], [x, y, 0.0], atol=1e-12)
        assert math.atan2(X[1, 0], X[0, 0]) == pytest.approx(theta, abs=1e-12)
        r = chain.ik(X[:3, 3], q)  # from the answer: the same branch comes back
        assert r.reachable
        np.testing.assert_allclose(
            r.q, planar_arm_ik(arm, [x, y], elbow_sign=1 if q[1] > 0 else -1).q, atol=1e-9
        )


def test_planar_arm_ik_takes_the_elbow_branch_nearest_the_start() -> None:
    arm = PlanarArm()
    chain = _arm_chain(arm)
    p = chain.fk(np.array([0.3, 1.0]))[:3, 3]
    assert chain.ik(p, np.array([0.3, 0.9])).q[1] > 0
    assert chain.ik(p, np.array([1.3, -0.9])).q[1] < 0


def test_planar_arm_ik_counts_the_height_off_the_plane() -> None:
    chain = _arm_chain(PlanarArm())
    r = chain.ik([0.3, 0.3, 0.002], np.zeros(2))
    assert not r.reachable and r.position_error_m == pytest.approx(0.002)
    with pytest.raises(ConfigError, match="own arm's hand centre"):
        PlanarArmIk(arm=PlanarArm())(chain.chain, np.zeros(3), np.zeros(3), np.zeros(2))


def test_tip_chain_validates_its_fields() -> None:
    chain = _arm_chain(PlanarArm())
    with pytest.raises(ConfigError, match="p_LT"):
        dataclasses.replace(chain, p_LT=np.array([0.0, np.inf, 0.0]))
    with pytest.raises(ConfigError, match="3 joint indices"):
        dataclasses.replace(chain, joint_indices=(0, 1, 2))


# (that the kinematics layer imports without mujoco is checked in tests/test_honesty.py)
