"""The robot registry: every entry compiles and its description matches its model (names, order,
limits, gains, FK against MuJoCo, IK round trips); duplicates and unknown names are errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import robot_checks as rc

from inhand.errors import ConfigError
from inhand.kinematics.hand import HandKinematics
from inhand.kinematics.planar_arm import PlanarArm
from inhand.models.arms import planar_dual_arm as pda
from inhand.models.hands import allegro, leap
from inhand.models.registry import ROBOTS, get_hand, get_robot, register_robot, unregister_robot
from inhand.models.robot import FingerOpening, GraspLayout

NAMES = sorted(ROBOTS)


@pytest.fixture(scope="module", params=NAMES)
def compiled(request):
    robot = get_robot(request.param)
    return robot, rc.compile_robot(robot)


def test_the_built_in_robots_are_registered() -> None:
    assert {"allegro", "leap", "planar-dual-arm"} <= set(NAMES)
    assert get_hand("leap") is leap.DESCRIPTION and get_robot("leap").dof == 16
    assert get_robot("allegro") is allegro.DESCRIPTION
    assert get_robot("planar-dual-arm") is pda.DESCRIPTION
    assert get_robot("allegro").dof == 16 and get_robot("planar-dual-arm").dof == 4


def test_joint_order_limits_gains_and_sensor_sites_match_the_model(compiled) -> None:
    robot, model = compiled
    rc.check_joints_and_gains(robot, model)


def test_open_posture_is_inside_the_limits(compiled) -> None:
    robot, model = compiled
    rc.check_postures(robot, model)


def test_each_chain_fk_matches_mujoco_site_poses(compiled) -> None:
    robot, model = compiled
    assert rc.check_fk_matches_mujoco(robot, model, np.random.default_rng(3)) < rc.FK_TOL


def test_each_chain_ik_round_trips(compiled) -> None:
    robot, _ = compiled
    assert rc.check_ik_round_trip(robot, np.random.default_rng(4)) < rc.IK_TOL_M


def test_kinematics_factory_gives_the_controller_model(compiled) -> None:
    robot, _ = compiled
    rc.check_kinematics_factory(robot)


def test_kinematics_parts_are_the_controller_types() -> None:
    assert isinstance(get_robot("allegro").kinematics(), HandKinematics)
    arms = get_robot("planar-dual-arm").kinematics()
    assert len(arms) == 2 and all(isinstance(a, PlanarArm) for a in arms)
    assert get_hand("allegro") is allegro.DESCRIPTION


def test_a_check_fails_on_a_wrong_description() -> None:
    """The FK check can fail: a chain whose tip is off by 1 mm."""
    robot = allegro.DESCRIPTION
    f = robot.chains[0]
    shifted = dataclasses.replace(f, tip_center_L=f.tip_center_L + np.array([0.0, 0.0, 1e-3]))
    wrong = dataclasses.replace(robot, chains=(shifted, *robot.chains[1:]))
    with pytest.raises(AssertionError):
        rc.check_fk_matches_mujoco(wrong, rc.compile_robot(wrong), np.random.default_rng(0))


def test_registering_a_duplicate_name_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="'allegro' is already registered"):
        register_robot(allegro.DESCRIPTION)
    copy = dataclasses.replace(pda.DESCRIPTION, summary="another")
    with pytest.raises(ConfigError, match="planar-dual-arm"):
        register_robot(copy)
    assert get_robot("planar-dual-arm") is pda.DESCRIPTION


def test_unknown_names_list_the_registered_robots() -> None:
    with pytest.raises(
        ConfigError, match=r"unknown robot 'teapot'.*allegro, kuka-pair, leap, planar-dual-arm"
    ):
        get_robot("teapot")
    with pytest.raises(ConfigError, match="teapot"):
        unregister_robot("teapot")
    with pytest.raises(ConfigError, match=r"not a hand; the hands are allegro, leap$"):
        get_hand("planar-dual-arm")
    with pytest.raises(ConfigError, match="no chain 'pinky'"):
        allegro.DESCRIPTION.chain("pinky")


def test_registry_view_is_read_only() -> None:
    with pytest.raises(TypeError):
        ROBOTS["x"] = allegro.DESCRIPTION  # type: ignore[index]


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"open_pose": (9.0,) * 16}, "outside the limits"),
        ({"lower": (5.0,) * 16}, "lower < upper"),
        ({"actuator_names": ("a",)}, "actuator_names has 1"),
        ({"joint_names": ("j",) * 16}, "unique"),
        ({"chains": ()}, "chain names"),
        ({"name": "two words"}, "one word"),
        ({"summary": ""}, "summary"),
        ({"upper": (*allegro.DESCRIPTION.upper[:-1], 3.0)}, "thumb's limits"),
    ],
)
def test_inconsistent_descriptions_are_config_errors(change, needle) -> None:
    with pytest.raises(ConfigError, match=needle):
        dataclasses.replace(allegro.DESCRIPTION, **change)


def test_grasp_layout_must_name_every_finger_and_unit_axes() -> None:
    layout = allegro.OPEN_LAYOUT
    fewer = dataclasses.replace(
        layout, fingers={"index": FingerOpening(lateral_offset_m=0.0, approach_side=1.0)}
    )
    with pytest.raises(ConfigError, match="grasp layout names"):
        dataclasses.replace(allegro.DESCRIPTION, grasp=fewer)
    with pytest.raises(ConfigError, match="unit"):
        dataclasses.replace(layout, approach_axis_B=(0.0, 0.0, 2.0))
    with pytest.raises(ConfigError, match="approach_side"):
        FingerOpening(lateral_offset_m=0.0, approach_side=0.5)
    assert isinstance(layout, GraspLayout)


def test_the_allegro_open_layout_is_the_reorient_one() -> None:
    """The facts world.py held: index/ring 25 mm to the sides, the thumb opposing."""
    lay = allegro.OPEN_LAYOUT
    c = np.array([0.1, 0.0, 0.08])
    np.testing.assert_array_equal(
        lay.tip_target("index", c, 0.03), c + np.array([0.0, 0.025, 0.03])
    )
    np.testing.assert_array_equal(
        lay.tip_target("ring", c, 0.03), c + np.array([0.0, -0.025, 0.03])
    )
    np.testing.assert_array_equal(lay.tip_target("thumb", c, 0.03), c + np.array([0.0, 0.0, -0.03]))
    np.testing.assert_array_equal(lay.approach("middle"), [0.0, 0.0, -1.0])
    np.testing.assert_array_equal(lay.approach("thumb"), [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(lay.pregrasp_pose, allegro.PREGRASP_POSE)
