"""The s1 trials' hand mount (``--palm``) and commanded rotation speed (``--speed``)."""

from __future__ import annotations

import argparse

import mujoco
import numpy as np
import pytest

from inhand.cli.main import main
from inhand.errors import ConfigError
from inhand.experiments.registry import get_experiment
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.suite import SuiteConfig, suite_trials
from inhand.experiments.reorient.world import trial_world


def _gravity_in_palm(palm: str) -> np.ndarray:
    world = trial_world(ReorientExperimentConfig(palm=palm))  # type: ignore[arg-type]
    model, data = world.model, world.plant.data
    palm_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, world.plant.config.palm_body)
    R_WP = data.xmat[palm_id].reshape(3, 3)
    g = R_WP.T @ model.opt.gravity
    return g / np.linalg.norm(g)


def test_the_palm_mount_turns_gravity_in_the_palm_frame() -> None:
    """The controller works in the palm frame; what the mount changes is where gravity points
    there: opposite for palm up and down, at right angles for sideways."""
    up, side, down = (_gravity_in_palm(p) for p in ("up", "side", "down"))
    assert float(up @ down) == pytest.approx(-1.0, abs=1e-9)
    assert abs(float(up @ side)) < 1e-9


def test_speed_sets_the_step_per_tick_and_scales_the_time_limit() -> None:
    base = ReorientExperimentConfig()
    fast = base.with_speed(20.0)
    assert base.rotation_speed_deg_s == pytest.approx(5.0)
    assert fast.controller.speed.step_deg == pytest.approx(20.0 * base.control_dt)
    assert fast.rotation_speed_deg_s == pytest.approx(20.0)
    assert fast.time_limit_s < base.time_limit_s


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan"), float("inf")])
def test_a_speed_that_is_not_positive_and_finite_is_refused(bad: float) -> None:
    with pytest.raises(ConfigError, match="speed"):
        ReorientExperimentConfig().with_speed(bad)
    with pytest.raises(ConfigError, match="speed"):
        SuiteConfig(trials=2, speed_deg_s=bad)


def test_an_unknown_palm_is_refused_naming_it(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ConfigError, match="'sideways'"):
        ReorientExperimentConfig(palm="sideways")  # type: ignore[arg-type]
    assert main(["run", "reorient-suite", "--palm", "left", "--trials", "1"]) == 2
    assert "'left'" in capsys.readouterr().err


def test_the_suite_options_reach_every_trial() -> None:
    entry = get_experiment("reorient-suite")
    p = argparse.ArgumentParser()
    p.add_argument("--seed", type=int, default=0)
    entry.add_arguments(p)
    config = entry.config_from_args(
        p.parse_args(["--trials", "3", "--palm", "side", "--speed", "10", "--seed", "4"])
    )
    assert isinstance(config, SuiteConfig)
    trials = suite_trials(config)
    assert len(trials) == 3
    assert all(t.palm == "side" for t in trials)
    assert all(t.rotation_speed_deg_s == pytest.approx(10.0) for t in trials)
    default = suite_trials(SuiteConfig(trials=3, seed=4))  # the same draws, default settings
    assert [t.axis_W for t in default] == [t.axis_W for t in trials]
    assert all(t.palm == "up" and t.rotation_speed_deg_s == pytest.approx(5.0) for t in default)
