"""The ``grasp`` experiment and the shared hand world: the Allegro grasps and holds a cube after
the hand-over lets go; the world puts the object at the grasp centre of a hand mounted anywhere;
bad inputs name themselves; the criteria can fail."""

from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pytest

from inhand.cli.main import main
from inhand.errors import ConfigError
from inhand.experiments.grasp.config import GraspExperimentConfig
from inhand.experiments.grasp.experiment import GraspExperiment
from inhand.experiments.grasp.metrics import GraspMetrics, grasp_criteria
from inhand.experiments.hand_world import HandWorldConfig, build_hand_world
from inhand.experiments.skeleton import run_experiment
from inhand.models.hands import allegro
from inhand.models.objects import get_object
from inhand.models.registry import get_hand
from inhand.spatial.transforms import apply


def test_the_allegro_holds_a_cube_after_the_hand_over_lets_go(tmp_path) -> None:
    """Short setting (0.5 s hold): all four tips touch at the end, the cube moved under 3 mm
    (measured 0.9 mm), forces within 1 N RMS of their targets (0.73 N), none above f_max 8 N + 1."""
    exp = GraspExperiment()
    report = run_experiment(exp, exp.fast_config(), tmp_path, echo=False)
    m = report.result.metrics
    assert report.result.status == "ok", report.result.failure_reason
    assert m["fingers"] == 4 and m["fingers_touching"] == 4
    assert m["grasp_settled"] and 0.3 < m["time_to_hold_s"] < 4.0
    assert m["object_motion_mm"] < 3.0
    assert m["force_rms_error_n"] < 1.0
    assert 2.5 < m["peak_force_n"] < 9.0
    assert sorted(report.result.artifacts) == ["forces.png", "trajectory.npz"]
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["config"]["robot"] == "allegro" and doc["object"]["name"] == "cube_50"


def test_the_world_holds_the_object_out_at_the_centre_of_a_hand_mounted_anywhere() -> None:
    """Base frame read from the builder: with the palm sideways the object still sits at the
    grasp centre in the palm frame, and each open fingertip is where the layout puts it."""
    robot = get_hand("allegro")
    center = np.array([0.07, 0.0, 0.03])
    world = build_hand_world(
        robot,
        get_object("sphere_55"),
        HandWorldConfig(center_B=(0.07, 0.0, 0.03), opening_m=0.06),
        np.random.default_rng(0),
        spec=allegro.build_allegro_hand(allegro.HandMount.SIDEWAYS),
    )
    truth = world.plant.truth()
    np.testing.assert_allclose(truth.X_PO[:3, 3], center, atol=1e-12)
    np.testing.assert_allclose(world.X_world_base[:3, 3], allegro.HandMount.SIDEWAYS.pos_W)
    data = world.plant.data
    for f in world.hand.fingers:
        site = world.model.site(f.tip_site).id
        p_B = apply(np.linalg.inv(world.X_world_base), data.site_xpos[site])
        target = robot.grasp.tip_target(f.name, center, 0.06)
        assert np.linalg.norm(p_B - target) < 1e-6, (f.name, p_B, target)
    assert [s.name for s in world.plant.sensors] == [f.sensor for f in world.hand.fingers]


def test_the_world_refuses_a_description_it_cannot_build_from() -> None:
    robot = get_hand("allegro")
    no_geom = dataclasses.replace(
        robot, sensors=tuple(dataclasses.replace(s, geom="") for s in robot.sensors)
    )
    with pytest.raises(ConfigError, match="names no geom"):
        build_hand_world(
            no_geom, get_object("cube_50"), HandWorldConfig(), np.random.default_rng(0)
        )
    no_centre = dataclasses.replace(
        robot, grasp=dataclasses.replace(robot.grasp, center_B=None, opening_m=None)
    )
    with pytest.raises(ConfigError, match="no default grasp centre"):
        build_hand_world(
            no_centre, get_object("cube_50"), HandWorldConfig(), np.random.default_rng(0)
        )
    wrong_sensor = dataclasses.replace(robot, sensors=robot.sensors[1:])
    with pytest.raises(ConfigError, match="finger index reads sensor 'index_force'"):
        build_hand_world(
            wrong_sensor, get_object("cube_50"), HandWorldConfig(), np.random.default_rng(0)
        )


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--robot", "teapot"], "unknown robot 'teapot'"),
        (["--robot", "planar-dual-arm"], "not a hand; the hands are allegro"),
        (["--object", "teapot"], "unknown object 'teapot'"),
        (["--center", "1,2"], "not three finite numbers"),
        (["--center", "0.5,0,0"], "cannot open to 65 mm"),
        (["--hold", "0"], "hold_s must be finite and > 0"),
    ],
)
def test_bad_inputs_exit_2_naming_the_value(args, needle, tmp_path, capsys) -> None:
    assert main(["run", "grasp", *args, "--out", str(tmp_path)]) == 2
    assert needle in capsys.readouterr().err
    assert not (tmp_path / "results.json").exists()


def _metrics(**change: object) -> GraspMetrics:
    good = GraspMetrics(
        grasp_settled=True, time_to_hold_s=1.0, fingers=2, fingers_touching=2,
        object_motion_mm=0.5, object_final_motion_mm=0.4, object_rotation_deg=0.1,
        force_rms_error_n=0.2, peak_force_n=5.0, broken=False, sim_time_s=3.0, wall_time_s=1.0,
    )  # fmt: skip
    return dataclasses.replace(good, **change)


def test_the_criteria_fail_where_the_grasp_did() -> None:
    def missed(m: GraspMetrics | None) -> set[str]:
        return {c.name for c in grasp_criteria(m, 1.0) if not c.passed}

    assert missed(_metrics()) == set()
    assert missed(_metrics(object_motion_mm=12.0)) == {"object_motion_mm"}
    assert missed(_metrics(fingers_touching=1)) == {"fingers_touching"}
    assert missed(_metrics(force_rms_error_n=1.5)) == {"force_rms_error_n"}
    assert missed(_metrics(broken=True)) == {"not_broken"}
    assert len(missed(None)) == 4


def test_the_config_checks_its_values() -> None:
    with pytest.raises(ConfigError, match="seed"):
        GraspExperimentConfig(seed=-1)
    with pytest.raises(ConfigError, match="opening_m"):
        GraspExperimentConfig(world=HandWorldConfig(opening_m=0.0))
    with pytest.raises(ConfigError, match="center_B"):
        GraspExperimentConfig(world=HandWorldConfig(center_B=(0.0, float("nan"), 0.0)))
    assert GraspExperimentConfig().world.center_B is None  # the hand's layout's


def test_a_base_pose_is_read_from_the_compiled_builder() -> None:
    from inhand.experiments.hand_world import base_pose

    mount = allegro.HandMount.PALM_DOWN
    X = base_pose(allegro.build_allegro_hand(mount), "palm")
    model = allegro.build_allegro_hand(mount).compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(X[:3, :3], data.xmat[model.body("palm").id].reshape(3, 3))
    np.testing.assert_allclose(X[:3, 3], mount.pos_W)
