"""The LEAP-like hand's finger chains: FK against MuJoCo, one structure for all four fingers,
and the damped least-squares IK they carry (no closed form for the LEAP finger)."""

from __future__ import annotations

import mujoco
import numpy as np

from inhand.kinematics.chain import point_jacobian
from inhand.kinematics.dls_ik import DlsIk
from inhand.kinematics.hand import FingerKind
from inhand.models.hands import leap
from inhand.models.hands import leap_constants as c
from inhand.spatial.transforms import from_pos_quat, invert

HAND = leap.leap_kinematics()


def test_fk_matches_the_compiled_model_sites_over_random_postures() -> None:
    """200 random postures: each tip frame (position and axes) is the model's site frame."""
    model, hand = leap.leap_robot_model(), HAND
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    worst_p, worst_R = 0.0, 0.0
    for _ in range(200):
        q = rng.uniform(hand.lower, hand.upper)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for f in hand.fingers:
            X = f.fk(q[list(f.joint_indices)])
            site = data.site(f.tip_site)
            worst_p = max(worst_p, float(np.linalg.norm(X[:3, 3] - site.xpos)))
            worst_R = max(worst_R, float(np.max(np.abs(X[:3, :3] - site.xmat.reshape(3, 3)))))
    assert worst_p < 1e-6 and worst_R < 1e-9, (worst_p, worst_R)


def test_every_finger_is_a_generic_chain_with_dls_ik() -> None:
    assert HAND.finger_names == ("index", "middle", "ring", "thumb")
    assert HAND.joint_names == c.JOINT_NAMES and HAND.n_joints == 16
    assert HAND.servo_stiffness_nm_per_rad == 3.0
    for i, f in enumerate(HAND.fingers):
        assert f.kind is FingerKind.GENERIC and isinstance(f.solver, DlsIk)
        assert f.joint_indices == tuple(range(4 * i, 4 * i + 4))
        assert [j.name for j in f.chain.joints] == [f"{f.name}_{j}" for j in c.FINGER_JOINTS]
        assert f.tip_site == f"{f.name}_tip" and f.sensor == f"{f.name}_force"


def test_the_four_fingers_share_one_structure_up_to_their_mounts() -> None:
    """Same joint axes, link offsets, limits and fingertip in every finger; only the first
    joint's pose differs, by the finger's mount transform X_WF."""
    reference = None
    for f in HAND.fingers:
        X_WF = from_pos_quat(*c.FINGER_MOUNTS[f.name])
        joints = f.chain.joints
        X_F0 = invert(X_WF) @ joints[0].X_PJ
        structure = (
            [X_F0] + [j.X_PJ for j in joints[1:]],
            [j.axis_J for j in joints],
            [(j.lower, j.upper) for j in joints],
            f.tip_center_L,
            f.tip_radius,
        )
        if reference is None:
            reference = structure
            continue
        for a, b in zip(reference[0], structure[0], strict=True):
            np.testing.assert_allclose(a, b, atol=1e-15)
        np.testing.assert_array_equal(reference[1], structure[1])
        assert reference[2] == structure[2]
        np.testing.assert_array_equal(reference[3], structure[3])
        assert reference[4] == structure[4]


def test_the_thumb_opposes_the_fingers() -> None:
    """At the same joints the thumb's tip is the middle finger's turned 180 deg about the palm
    normal through the point midway between their mcp axes."""
    rng = np.random.default_rng(1)
    middle, thumb = HAND.finger("middle"), HAND.finger("thumb")
    z_mid = c.THUMB_MOUNT_Z / 2.0
    for _ in range(20):
        q = rng.uniform(middle.lower, middle.upper)
        p_m, p_t = middle.fk(q)[:3, 3], thumb.fk(q)[:3, 3]
        np.testing.assert_allclose(p_t, [p_m[0], -p_m[1], 2 * z_mid - p_m[2]], atol=1e-12)


def test_mcp_pip_dip_flex_towards_the_palm_normal() -> None:
    """At q = 0 each flexion joint moves the fingertip towards +x (out of the palm)."""
    for f in HAND.fingers:
        J = point_jacobian(f.chain, np.zeros(4), f.tip_center_L)
        assert J[0, 0] > 0.1 and J[0, 2] > 0.07 and J[0, 3] > 0.03, (f.name, J)
        assert abs(J[1, 1]) > 0.08  # rot moves the tip across the palm


def test_dls_ik_reaches_fk_targets_from_a_perturbed_start() -> None:
    """FK of random joints, then IK from those joints perturbed by 0.2 rad: DLS finds the
    solution nearest its start, so a few starts end at a joint limit short of the target
    (6 of these 1000, 3-27 mm short); those must say so, the others reach 1 um."""
    rng = np.random.default_rng(2)
    reached, trials = 0, 0
    for f in HAND.fingers:
        lo, hi = f.lower, f.upper
        for _ in range(250):
            q = rng.uniform(lo, hi)
            p = f.fk(q)[:3, 3]
            r = f.ik(p, np.clip(q + rng.normal(0.0, 0.2, 4), lo, hi))
            assert np.all(lo <= r.q) and np.all(r.q <= hi)
            miss = float(np.linalg.norm(f.fk(r.q)[:3, 3] - p))
            assert abs(miss - r.position_error_m) < 1e-12
            assert r.reachable == (miss < 1e-6)
            reached += r.reachable
            trials += 1
    assert reached >= 0.98 * trials, (reached, trials)


def test_dls_ik_reports_a_target_out_of_reach() -> None:
    f = HAND.finger("index")
    r = f.ik(np.array([0.0, 0.05, 0.30]), np.zeros(4))  # 300 mm out: the finger is 139 mm
    assert not r.reachable and r.position_error_m > 0.15
