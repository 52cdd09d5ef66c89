"""The shared grasp keeping on synthetic fingertip states: the s1 force law, balancing, centroid.

Every fingertip state is built by hand: the distal-link poses come from the hand's forward
kinematics at a fixed posture, the contact force magnitude and validity are chosen by the test.
Expected values are computed here independently (fingertip stiffness from the Jacobian).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from inhand.control.circular_reorientation import ReorientConfig
from inhand.control.fingertips import FingertipState
from inhand.control.grasp_acquisition import GraspConfig
from inhand.control.grasp_keeping import (
    ForceKeepingConfig,
    centroid_hold,
    force_targets,
    keep_grasp,
    tip_centroid,
)
from inhand.errors import ConfigError
from inhand.estimation.fingertip_contact import FingertipContact
from inhand.kinematics.chain import forward_kinematics, point_jacobian
from inhand.models.hands.allegro import (
    KP,
    PREGRASP_POSE,
    TIP_COMPLIANCE_M_PER_N,
    allegro_kinematics,
)

HAND = allegro_kinematics()
Q = np.array(PREGRASP_POSE, dtype=float)
DOWN, UP = np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, 1.0])
#: Outward normals of a box held by three fingers from above and the thumb from below.
NORMALS_W = {"index": DOWN, "middle": DOWN, "ring": DOWN, "thumb": UP}


def _X_WL(name: str) -> np.ndarray:
    f = HAND.finger(name)
    return forward_kinematics(f.chain, Q[list(f.joint_indices)])


def _tips(forces_n: dict[str, float]) -> dict[str, FingertipState]:
    """Every finger at posture Q; a finger named in ``forces_n`` touches with that force."""
    out = {}
    for f in HAND.fingers:
        X = _X_WL(f.name)
        touching = f.name in forces_n
        n_W = NORMALS_W[f.name] if touching else np.zeros(3)
        contact = FingertipContact(
            valid=touching,
            force_n=forces_n.get(f.name, 0.0),
            p_L=f.tip_center_L,
            normal_L=X[:3, :3].T @ n_W,
            force_L=-forces_n.get(f.name, 0.0) * (X[:3, :3].T @ n_W),
        )
        p_W = X[:3, :3] @ f.tip_center_L + X[:3, 3]
        out[f.name] = FingertipState(contact=contact, X_WL=X, p_W=p_W, normal_W=n_W)
    return out


def _stiffness(name: str, n_W: np.ndarray) -> float:
    """1 / (|J^T n|^2 / kp + pad compliance), N/m."""
    f = HAND.finger(name)
    J = point_jacobian(f.chain, Q[list(f.joint_indices)], f.tip_center_L)
    return 1.0 / (float(np.sum((J.T @ n_W) ** 2)) / KP + TIP_COMPLIANCE_M_PER_N)


def test_defaults_are_the_controllers_former_ones() -> None:
    keep = ForceKeepingConfig()
    assert (keep.f_desired_n, keep.lambda_m_per_n, keep.loop_gain, keep.max_push_m) == (
        5.0, 0.0001, 0.05, 0.001
    )  # fmt: skip
    assert (keep.balance_forces, keep.f_min_n, keep.f_max_n, keep.centroid_gain) == (
        True, 2.5, 8.0, 0.05
    )  # fmt: skip
    assert GraspConfig().keeping == keep
    assert ReorientConfig().keeping == dataclasses.replace(keep, loop_gain=0.01)


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"f_desired_n": float("nan")}, r"ForceKeepingConfig\.f_desired_n must be .* got nan"),
        ({"lambda_m_per_n": 0.0}, r"ForceKeepingConfig\.lambda_m_per_n .* got 0\.0"),
        ({"max_push_m": -1e-3}, r"ForceKeepingConfig\.max_push_m .* got -0\.001"),
        ({"f_min_n": 6.0}, r"f_min_n <= f_desired_n <= f_max_n, got 6\.0, 5\.0, 8\.0"),
        ({"f_max_n": 4.0}, r"got 2\.5, 5\.0, 4\.0"),
        ({"centroid_gain": 1.0}, r"centroid_gain must be in \[0, 1\), got 1\.0"),
        ({"centroid_gain": -0.1}, r"centroid_gain must be in \[0, 1\), got -0\.1"),
        ({"loop_gain": 0.0}, r"loop_gain must be finite and > 0, got 0\.0"),
        ({"loop_gain": float("inf")}, r"loop_gain must be finite and > 0, got inf"),
    ],
)
def test_config_rejects_bad_values_naming_them(kwargs: dict, needle: str) -> None:
    with pytest.raises(ConfigError, match=needle):
        ForceKeepingConfig(**kwargs)


def test_balanced_targets_of_three_fingers_against_the_thumb_nearly_cancel() -> None:
    """(I + w G) f = f_d 1 with w = 10: fingers a, thumb b solve 31 a - 10 b = 5, 11 b - 30 a = 5,
    so a = 105/41 N, b = 305/41 N and the resultant 3a - b is 10/41 N (10 N for equal f_d)."""
    targets = force_targets(ForceKeepingConfig(), NORMALS_W)
    for name in ("index", "middle", "ring"):
        assert targets[name] == pytest.approx(105.0 / 41.0, rel=1e-12)
    assert targets["thumb"] == pytest.approx(305.0 / 41.0, rel=1e-12)
    resultant = sum(targets[n] * NORMALS_W[n] for n in NORMALS_W)
    assert np.linalg.norm(resultant) == pytest.approx(10.0 / 41.0, rel=1e-9)
    # the optimality condition of min |f - f_d|^2 + w |sum f_i n_i|^2: f - f_d + w G f = 0
    n = np.array([NORMALS_W[k] for k in targets])
    f = np.array(list(targets.values()))
    np.testing.assert_allclose(f - 5.0 + 10.0 * (n @ n.T) @ f, 0.0, atol=1e-12)


def test_opposed_pair_gets_f_d_each_and_lone_or_unbalanced_fingers_get_f_d() -> None:
    pair = force_targets(ForceKeepingConfig(), {"index": DOWN, "thumb": UP})
    assert pair == pytest.approx({"index": 5.0, "thumb": 5.0}, rel=1e-12)
    assert force_targets(ForceKeepingConfig(), {"thumb": UP}) == {"thumb": 5.0}
    plain = force_targets(ForceKeepingConfig(balance_forces=False), NORMALS_W)
    assert plain == dict.fromkeys(NORMALS_W, 5.0)
    assert force_targets(ForceKeepingConfig(), {}) == {}


def test_balanced_targets_are_clipped_to_f_max() -> None:
    targets = force_targets(ForceKeepingConfig(f_max_n=6.0), NORMALS_W)
    assert targets["thumb"] == 6.0
    assert targets["index"] == pytest.approx(105.0 / 41.0, rel=1e-12)


@pytest.mark.parametrize(("error_n", "sign"), [(-1.5, +1.0), (+2.0, -1.0)])
def test_force_law_moves_each_tip_along_its_push_axis_by_lambda_e(
    error_n: float, sign: float
) -> None:
    """s1 Sec. II.B/III: delta = +lambda|e| (in) for e <= 0, -lambda|e| (out) for e > 0, along the
    push axis z, lambda = loop_gain / k; z need not be the contact normal."""
    cfg = ForceKeepingConfig(balance_forces=False, loop_gain=0.05)
    tips = _tips(dict.fromkeys(NORMALS_W, 5.0 + error_n))
    tilt = np.array([0.0, 0.6, 0.8])  # push axes 37 deg off the normals
    push = {n: -np.sign(v[2]) * tilt * np.array([1.0, 1.0, -1.0]) for n, v in NORMALS_W.items()}
    step = keep_grasp(cfg, HAND, Q, tips, push)
    for name, z in push.items():
        lam = 0.05 / _stiffness(name, z)
        expected = sign * lam * abs(error_n)
        assert abs(expected) < cfg.max_push_m  # the bound is not what is tested here
        assert step.push_m[name] == pytest.approx(expected, rel=1e-9)
        assert step.targets_n[name] == 5.0
    assert np.all(step.anchor_W == 0.0)  # no centroid reference given: no hold


def test_fixed_lambda_and_the_per_tick_bound() -> None:
    cfg = ForceKeepingConfig(balance_forces=False, loop_gain=None, lambda_m_per_n=0.0001)
    push = dict(NORMALS_W)
    step = keep_grasp(cfg, HAND, Q, _tips({"index": 3.0, "thumb": 30.0}), push)
    # index: e = -2 N -> +0.2 mm into the object; thumb: e = +25 N asks -2.5 mm, bounded to -1 mm
    assert step.push_m["index"] == pytest.approx(0.0002, rel=1e-12)
    assert step.push_m["thumb"] == -0.001
    assert set(step.push_m) == set(step.targets_n) == {"index", "thumb"}


def test_centroid_hold_moves_back_by_the_gain_times_the_drift() -> None:
    c, ref = np.array([0.10, -0.02, 0.03]), np.array([0.09, -0.02, 0.035])
    np.testing.assert_allclose(centroid_hold(c, ref, 0.05), [-0.0005, 0.0, 0.00025], atol=1e-15)
    # in a tick: every finger on target (delta = 0), the grasp drifted by d since the reference
    drift = np.array([0.002, -0.001, 0.0005])
    cfg = ForceKeepingConfig(balance_forces=False, centroid_gain=0.05)
    tips = _tips(dict.fromkeys(NORMALS_W, 5.0))
    centres = [_X_WL(f.name)[:3, :3] @ f.tip_center_L + _X_WL(f.name)[:3, 3] for f in HAND.fingers]
    np.testing.assert_allclose(tip_centroid(HAND, tips), np.mean(centres, axis=0), atol=1e-15)
    ref = np.mean(centres, axis=0) - drift
    step = keep_grasp(cfg, HAND, Q, tips, NORMALS_W, centroid_ref_W=ref)
    np.testing.assert_allclose(step.anchor_W, -0.05 * drift, atol=1e-15)
    assert step.push_m == dict.fromkeys(NORMALS_W, 0.0)
    # no reference, a finger out of contact or the gain 0: no hold
    assert np.all(keep_grasp(cfg, HAND, Q, tips, NORMALS_W).anchor_W == 0.0)
    three = _tips({"index": 5.0, "middle": 5.0, "thumb": 5.0})
    step = keep_grasp(cfg, HAND, Q, three, NORMALS_W, centroid_ref_W=ref)
    assert "ring" not in step.push_m
    assert np.all(step.anchor_W == 0.0)
    off = dataclasses.replace(cfg, centroid_gain=0.0)
    assert np.all(keep_grasp(off, HAND, Q, tips, NORMALS_W, centroid_ref_W=ref).anchor_W == 0.0)


def test_targets_balance_over_the_given_normals_not_the_push_axes() -> None:
    cfg = ForceKeepingConfig()
    tips = _tips(dict.fromkeys(NORMALS_W, 4.0))
    same = {n: DOWN for n in NORMALS_W}  # push axes that would not balance like the normals
    step = keep_grasp(cfg, HAND, Q, tips, same, normals_W=NORMALS_W)
    assert step.targets_n == pytest.approx(force_targets(cfg, NORMALS_W), rel=1e-12)
    pushed = keep_grasp(cfg, HAND, Q, tips, same)
    assert pushed.targets_n == pytest.approx(force_targets(cfg, same), rel=1e-12)
