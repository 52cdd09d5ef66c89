import numpy as np
import pytest

from inhand.control.interface import Command, Observation
from inhand.errors import ConfigError
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.sensors.readings import JointState


def _obs(t=1.0, t_joints=1.0, valid=True):
    return Observation(
        t=t, joints=JointState(t=t_joints, valid=valid, q=np.zeros(3)), q_command=np.zeros(3)
    )


def _filter(max_step=0.1):
    cfg = SafetyConfig(q_lower=-np.ones(3), q_upper=np.ones(3), max_step_rad=max_step)
    return SafetyFilter(cfg, np.zeros(3))


def test_nan_command_holds_last_good_and_reports_fault():
    f = _filter()
    f.filter(Command(q_target=np.array([0.05, 0.0, 0.0])), _obs())
    v = f.filter(Command(q_target=np.array([np.nan, 0.0, 0.0])), _obs())
    assert v.fault == "non-finite joint target"
    np.testing.assert_allclose(v.command.q_target, [0.05, 0.0, 0.0])


def test_clamps_to_limits_and_rate_limits():
    f = _filter(max_step=0.1)
    v = f.filter(Command(q_target=np.array([5.0, -5.0, 0.02])), _obs())
    np.testing.assert_allclose(v.command.q_target, [0.1, -0.1, 0.02])
    assert v.clamped and not v.fault
    for _ in range(30):
        v = f.filter(Command(q_target=np.array([5.0, -5.0, 0.02])), _obs())
    np.testing.assert_allclose(v.command.q_target, [1.0, -1.0, 0.02])


def test_stale_or_invalid_joint_reading_is_a_safe_hold():
    f = _filter()
    v = f.filter(Command(q_target=np.array([0.05, 0, 0])), _obs(t=1.0, t_joints=0.5))
    assert "stale" in v.fault
    np.testing.assert_allclose(v.command.q_target, 0.0)
    v = f.filter(Command(q_target=np.array([0.05, 0, 0])), _obs(valid=False))
    assert "stale" in v.fault


def test_wrong_shape_is_a_fault():
    f = _filter()
    v = f.filter(Command(q_target=np.zeros(4)), _obs())
    assert "shape" in v.fault


def test_bad_config_names_the_value():
    with pytest.raises(ConfigError, match="max_step_rad"):
        SafetyConfig(q_lower=-np.ones(2), q_upper=np.ones(2), max_step_rad=0.0)
    with pytest.raises(ConfigError, match="below"):
        SafetyConfig(q_lower=np.ones(2), q_upper=np.ones(2))
