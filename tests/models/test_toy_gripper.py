"""A robot defined entirely here: a two-finger planar gripper, registered at test time.

Each finger is two hinges about the palm's y (so it moves in the palm's x-z plane) and ends in
a fingertip sphere with a site, named as the Allegro's are (``<finger>_tip``); position
actuators share the joints' names. No closed form: its fingers carry damped least-squares IK.
It must pass the same checks as the built-in robots, and be a hand an experiment grasps with:
registered here and nowhere else, it runs the ``grasp`` experiment through the skeleton and the
CLI (issue 8: adding a robot is one module and one registration).
"""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest
import robot_checks as rc

from inhand.cli.main import main
from inhand.kinematics.chain import RevoluteJoint, SerialChain
from inhand.kinematics.dls_ik import DlsIk
from inhand.kinematics.finger_ik import solve_finger_ik
from inhand.kinematics.hand import FingerKind, FingerKinematics, HandKinematics
from inhand.models.registry import ROBOTS, get_hand, register_robot, unregister_robot
from inhand.models.robot import (
    FingerOpening,
    GraspLayout,
    RobotDescription,
    SensorMount,
    ServoGains,
)

NAME = "toy-gripper"
FINGERS = ("left", "right")
BASE_X = {"left": -0.03, "right": 0.03}  # finger base on the palm, m along palm x
BASE_Z = 0.01  # m
L1, L2 = 0.05, 0.04  # link lengths, m (the tip sphere's centre ends link 2)
TIP_RADIUS = 0.01  # m
# per finger: (j0 range, j1 range), rad; a positive angle about +y turns z towards +x (inwards
# for the left finger)
LIMITS = {
    "left": ((-0.8, 1.2), (-0.2, 1.6)),
    "right": ((-1.2, 0.8), (-1.6, 0.2)),
}
KP, DAMPING = 2.0, 0.05  # N m/rad, N m s/rad
JOINT_NAMES = tuple(f"{f}_j{i}" for f in FINGERS for i in range(2))
PALM_POS, PALM_QUAT = (0.1, -0.05, 0.2), (math.cos(0.3), math.sin(0.3), 0.0, 0.0)
OPEN_POSE = (0.0, 0.3, 0.0, -0.3)
PREGRASP_POSE = (0.3, 0.6, -0.3, -0.6)
GRASP_CENTER = (0.0, 0.0, 0.08)  # where it expects an object, m in the palm frame
OPENING = 0.045  # m: the tips wait 45 mm either side, room for a 60 mm cylinder


def build_toy_gripper() -> mujoco.MjSpec:
    """The gripper alone, its palm fixed at PALM_POS / PALM_QUAT in the world."""
    spec = mujoco.MjSpec()
    spec.modelname = "toy_gripper"
    spec.compiler.degree = False
    palm = spec.worldbody.add_body(name="palm", pos=PALM_POS, quat=PALM_QUAT)
    palm.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=(0.045, 0.015, 0.005), mass=0.2)
    for f in FINGERS:
        parent = palm
        for i, (pos, length) in enumerate((((BASE_X[f], 0.0, BASE_Z), L1), ((0, 0, L1), L2))):
            body = parent.add_body(name=f"{f}_link{i}", pos=pos)
            name = f"{f}_j{i}"
            body.add_joint(name=name, axis=(0, 1, 0), range=LIMITS[f][i], damping=DAMPING)
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=(0, 0, 0, 0, 0, length - TIP_RADIUS),
                size=(0.006, 0, 0),
                mass=0.02,
            )
            act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
            act.set_to_position(kp=KP)
            parent = body
        tip = (0.0, 0.0, L2)
        parent.add_geom(
            name=f"{f}_tip", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=(TIP_RADIUS, 0, 0),
            pos=tip, mass=0.005, condim=4, priority=1,
        )  # fmt: skip
        parent.add_site(name=f"{f}_tip", pos=tip, size=(0.002, 0, 0))
    spec.add_key(name="open", qpos=list(OPEN_POSE), ctrl=list(OPEN_POSE))
    return spec


def _translation(p: tuple[float, float, float]) -> np.ndarray:
    X = np.eye(4)
    X[:3, 3] = p
    return X


def _finger(f: str, index: int) -> FingerKinematics:
    joints = tuple(
        RevoluteJoint(name=f"{f}_j{i}", X_PJ=_translation(pos), axis_J=np.array([0, 1.0, 0]),
                      lower=LIMITS[f][i][0], upper=LIMITS[f][i][1])
        for i, pos in enumerate(((BASE_X[f], 0.0, BASE_Z), (0.0, 0.0, L1)))
    )  # fmt: skip
    return FingerKinematics(
        name=f,
        kind=FingerKind.GENERIC,
        chain=SerialChain(name=f, joints=joints),
        joint_indices=(2 * index, 2 * index + 1),
        tip_center_L=np.array([0.0, 0.0, L2]),
        tip_radius=TIP_RADIUS,
        sensor=f"{f}_force",
        ik_solver=DlsIk(),
    )


def toy_kinematics() -> HandKinematics:
    """The gripper as a controller knows it (palm frame = the palm body's)."""
    return HandKinematics(
        name="toy_gripper",
        joint_names=JOINT_NAMES,
        fingers=tuple(_finger(f, i) for i, f in enumerate(FINGERS)),
        servo_stiffness_nm_per_rad=KP,
    )


def toy_description() -> RobotDescription[HandKinematics]:
    hand = toy_kinematics()
    return RobotDescription(
        name=NAME,
        summary="a two-finger planar gripper defined in a test",
        source="this test",
        licence="BSD-3-Clause (this project)",
        build_spec=build_toy_gripper,
        base_body="palm",
        joint_names=JOINT_NAMES,
        actuator_names=JOINT_NAMES,
        lower=tuple(float(v) for v in hand.lower),
        upper=tuple(float(v) for v in hand.upper),
        gains=ServoGains(kp_nm_per_rad=KP, damping_nms_per_rad=DAMPING),
        chains=hand.chains,
        sensors=tuple(
            SensorMount(name=f"{f}_force", kind="fingertip-force", site=f"{f}_tip", geom=f"{f}_tip")
            for f in FINGERS
        ),
        open_pose=OPEN_POSE,
        kinematics=toy_kinematics,
        grasp=GraspLayout(
            lateral_axis_B=(0.0, 1.0, 0.0),
            approach_axis_B=(1.0, 0.0, 0.0),
            fingers={
                "left": FingerOpening(lateral_offset_m=0.0, approach_side=-1.0),
                "right": FingerOpening(lateral_offset_m=0.0, approach_side=1.0),
            },
            pregrasp_pose=PREGRASP_POSE,
            center_B=GRASP_CENTER,
            opening_m=OPENING,
        ),
    )


@pytest.fixture
def registered():
    robot = register_robot(toy_description())
    yield robot
    unregister_robot(NAME)
    assert NAME not in ROBOTS


def test_it_is_registered_only_while_the_test_holds_it(registered, capsys) -> None:
    assert ROBOTS[NAME] is registered
    assert get_hand(NAME) is registered
    assert main(["list"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if NAME in x)
    assert "4 DOF" in line and "two-finger planar gripper" in line


def test_it_passes_the_registry_checks(registered) -> None:
    rc.check_robot(registered, seed=7)


def test_its_fingers_use_dls_and_solve_finger_ik_delegates_to_it(registered) -> None:
    hand = registered.kinematics()
    rng = np.random.default_rng(8)
    for f in hand.fingers:
        assert isinstance(f.solver, DlsIk)
        q = rng.uniform(f.lower, f.upper)
        p = f.fk(q)[:3, 3]
        q0 = np.clip(q + 0.1, f.lower, f.upper)
        r = solve_finger_ik(f, p, f.tip_center_L, q0)
        np.testing.assert_array_equal(r.q, f.ik(p, q0).q)
        assert r.reachable and r.position_error_m < 1e-6


def test_it_opens_around_a_grasp_centre_from_its_layout(registered) -> None:
    """Each tip reaches its waiting point 20 mm to its side of a centre 80 mm above the palm,
    and closes towards the other."""
    hand, layout = registered.kinematics(), registered.grasp
    centre = np.array([0.0, 0.0, 0.08])
    q = np.array(layout.pregrasp_pose)
    for f in hand.fingers:
        target = layout.tip_target(f.name, centre, 0.02)
        r = f.ik(target, q[list(f.joint_indices)])
        assert r.reachable, (f.name, r)
        np.testing.assert_allclose(f.fk(r.q)[:3, 3], target, atol=1e-6)
    assert layout.approach("left")[0] == 1.0 and layout.approach("right")[0] == -1.0


def test_a_target_out_of_reach_is_reported_not_raised(registered) -> None:
    f = registered.kinematics().finger("left")
    r = f.ik([0.0, 0.0, 0.5], np.zeros(2))
    assert not r.reachable and r.position_error_m > 0.3
    assert np.all(r.q >= f.lower) and np.all(r.q <= f.upper)


GRASP_OBJECT = "cylinder_60"  # 60 mm across, 0.1 kg, mu 1: between the 45 mm-open tips


def _grasp(tmp_path, *extra: str) -> dict:
    out = tmp_path / "grasp"
    argv = ["run", "grasp", "--robot", NAME, "--object", GRASP_OBJECT, "--out", str(out)]
    assert main([*argv, *extra]) == 0
    return json.loads((out / "results.json").read_text())


def test_it_grasps_and_holds_through_the_grasp_experiment(registered, tmp_path) -> None:
    """Closed on a held-out cylinder, the hand-over let go: 1.5 s later both tips still touch,
    the object has moved under 2 mm (measured 0.6 mm) and each tip's force stayed within
    0.5 N RMS of its balanced target (measured 0.23 N), inside the 2.5-8 N target band."""
    doc = _grasp(tmp_path, "--hold", "1.5")
    m = doc["metrics"]
    assert doc["status"] == "ok", doc["failure_reason"]
    assert all(c["passed"] for c in doc["criteria"])
    assert m["grasp_settled"] and m["fingers"] == 2 and m["fingers_touching"] == 2
    assert m["object_motion_mm"] < 2.0
    assert m["force_rms_error_n"] < 0.5
    assert not m["broken"]
    rows = np.load(tmp_path / "grasp" / "trajectory.npz")
    hold = rows["phase"] == "hold"
    for f in FINGERS:
        force, target = rows[f"force_{f}_n"][hold], rows[f"target_{f}_n"][hold]
        assert np.all(force > 1.5), (f, force.min())
        assert np.all((target >= 2.5) & (target <= 8.0)), (f, target.min(), target.max())
        assert abs(force[-1] - target[-1]) < 0.5, (f, force[-1], target[-1])
    assert np.max(rows["object_motion_m"][hold]) * 1e3 == pytest.approx(m["object_motion_mm"])


def test_a_grasp_given_no_time_to_close_fails_with_its_reason(registered, tmp_path) -> None:
    """The procedure can fail: 0.1 s is not enough to reach the object 45 mm away at 30 mm/s,
    so the hand-over is never let go and the result says why."""
    doc = _grasp(tmp_path, "--grasp-time", "0.1")
    assert doc["status"] == "failed"
    assert "no settled grasp within 0.1 s (0 of 2 fingers touching" in doc["failure_reason"]
