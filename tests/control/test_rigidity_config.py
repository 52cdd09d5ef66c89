"""The rigidity controller's settings and tasks refuse bad values, naming them."""

from __future__ import annotations

import numpy as np
import pytest

from inhand.control.interface import Observation
from inhand.control.rigidity import RigidityController
from inhand.control.rigidity_config import FragileGraspTask, RigidityConfig, TrackPathTask
from inhand.errors import ConfigError
from inhand.models.hands.leap import leap_kinematics
from inhand.sensors.readings import JointState


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("mode", "fast", "mode"),
        ("k_mode", "guess", "k_mode"),
        ("press_steps_m", (0.002, 0.001), "press_steps_m"),
        ("press_steps_m", (0.001,), "press_steps_m"),
        ("k_paper_mm_per_n", (3.0, -1.0, 9.0), "k_paper_mm_per_n"),
        ("rate_hz", 0.0, "rate_hz"),
        ("pose_window", 0, "pose_window"),
    ],
)
def test_config_names_the_bad_value(field: str, value: object, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        RigidityConfig(**{field: value})  # type: ignore[arg-type]


def test_paper_k_converts_to_metres_per_newton() -> None:
    assert np.allclose(RigidityConfig().k_paper_m_per_n, [0.003, 0.003, 0.009])


def _task(**kw: object) -> FragileGraspTask:
    base: dict[str, object] = dict(
        center_B=(0.1, 0.0, -0.05), mass_kg=0.05, mu=0.6, max_force_n=10.0, squeeze_n=0.5,
        g_B=(-9.81, 0.0, 0.0),
    )  # fmt: skip
    base.update(kw)
    return FragileGraspTask(**base)  # type: ignore[arg-type]


def test_tasks_refuse_bad_values() -> None:
    with pytest.raises(ConfigError, match="squeeze_n"):
        _task(squeeze_n=12.0)
    with pytest.raises(ConfigError, match="center_B"):
        _task(center_B=(0.1, 0.0))
    with pytest.raises(ConfigError, match="mass_kg"):
        _task(mass_kg=-1.0)
    with pytest.raises(ConfigError, match="path_T"):
        TrackPathTask(path_T=np.zeros((1, 3)), speed_m_s=0.004)
    with pytest.raises(ConfigError, match="speed_m_s"):
        TrackPathTask(path_T=np.zeros((2, 3)), speed_m_s=0.0)


def test_a_path_needs_a_held_object() -> None:
    hand = leap_kinematics()
    ctl = RigidityController(
        RigidityConfig(), hand, X_BC=np.eye(4), camera_sensor="cam", effort_sensor="effort"
    )
    q = np.zeros(hand.n_joints)
    obs = Observation(t=0.0, joints=JointState(t=0.0, q=q, names=hand.joint_names), q_command=q)
    ctl.reset(obs, _task())
    assert ctl.phase == "bias"
    with pytest.raises(ConfigError, match="held object"):
        ctl.reset(obs, TrackPathTask(path_T=np.zeros((2, 3)), speed_m_s=0.004))
