"""s3's yarn square (Sec. III.B.1): the fingertips in free space keep their distances.

The run is the experiment's own (``run_yarn``) on a shorter square; the controller's pieces are
checked on their own: a common translation of every target, the shape reached before the path,
and malformed tasks named.
"""

from __future__ import annotations

import numpy as np
import pytest

from inhand.control.interface import Observation, Status
from inhand.control.rigid_tips import RigidTipPath, RigidTipPathConfig, TipPathTask
from inhand.errors import ConfigError
from inhand.experiments.rigidity.config import RigidityRunConfig
from inhand.experiments.rigidity.metrics import trial_metrics
from inhand.experiments.rigidity.yarn import YARN_SPAN, run_yarn
from inhand.sensors.readings import JointState


@pytest.fixture(scope="module")
def yarn():
    config = RigidityRunConfig(task="yarn", square_mm=6.0, speed_mm_s=6.0, baseline=False)
    trial = run_yarn(config)
    return config, trial, trial_metrics(trial)


def test_the_yarn_square_keeps_the_fingertip_distances(yarn) -> None:
    """Issue 10: TRD <= 2 % over the square, in free space (nothing is touched)."""
    _, trial, m = yarn
    assert not trial.failure
    assert m["trd_max_pct"] <= 2.0
    assert m["peak_force_n"] == 0.0 and not m["crushed"]  # the yarn carries no load


def test_the_fingertips_trace_the_square(yarn) -> None:
    """The fingertips' centroid passes every corner within 1 mm, and the square it drew spans
    the commanded side in both axes of its plane."""
    config, trial, m = yarn
    assert m["path_completed"] and m["max_waypoint_miss_mm"] < 1.0
    track = trial.rows.column("ctl_phase_index") == 5.0
    p = trial.rows.column("tag_B")[track]
    X = trial.path_start_B
    in_plane = (p - X[:3, 3]) @ X[:3, :2] * 1e3  # mm, along the spread and the squeeze axis
    span = in_plane.max(axis=0) - in_plane.min(axis=0)
    np.testing.assert_allclose(span, config.square_mm, atol=0.3)


def _hand():
    from inhand.experiments.rigidity.world import build_rigidity_world

    config = RigidityRunConfig(task="yarn")
    return build_rigidity_world(config, config.object(), np.random.default_rng(0)).hand_world


def _observation(q: np.ndarray, t: float) -> Observation:
    return Observation(t=t, joints=JointState(t=t, q=q), q_command=q)


def test_every_target_moves_by_the_same_offset_once_the_shape_is_reached() -> None:
    """v_i = u for every fingertip (R(x) v = 0): the commanded tips keep their distances, and
    the shape is where the fingertips are when the path starts."""
    hw = _hand()
    hand = hw.hand
    q0 = np.asarray(hw.plant.read().q_command, dtype=float)
    tips = hand.tip_centres(q0)
    shape = tips + np.array([0.0, 0.0, 0.01])
    path = np.array([[0.0, 0.0, 0.0], [0.0, 0.004, 0.0]])
    task = TipPathTask(shape_B=shape, path_B=path, speed_m_s=0.004)
    cfg = RigidTipPathConfig(shape_s=0.2, hold_s=0.1, gravity_feedforward=False)
    ctl = RigidTipPath(cfg, hand)
    ctl.reset(_observation(q0, 0.0), task)
    commanded = []
    for k in range(int((0.3 + 1.0) / cfg.dt) + 2):
        cmd, status = ctl.step(_observation(q0, k * cfg.dt))
        q = np.asarray(cmd.q_target)
        commanded.append(hand.tip_centres(q))
        if status.code is Status.DONE:
            break
    assert status.code is Status.DONE
    first = commanded[int(0.3 / cfg.dt) + 1]  # on the path
    np.testing.assert_allclose(first, shape, atol=2e-4)
    moved = commanded[-1] - first
    np.testing.assert_allclose(moved, np.broadcast_to([0.0, 0.004, 0.0], moved.shape), atol=3e-4)


def test_malformed_tasks_are_named() -> None:
    with pytest.raises(ConfigError, match="shape_B"):
        TipPathTask(shape_B=np.zeros((4, 2)), path_B=np.zeros((2, 3)), speed_m_s=0.004)
    with pytest.raises(ConfigError, match="path_B"):
        TipPathTask(shape_B=np.zeros((4, 3)), path_B=np.full((2, 3), np.nan), speed_m_s=0.004)
    with pytest.raises(ConfigError, match="speed"):
        TipPathTask(shape_B=np.zeros((4, 3)), path_B=np.eye(3)[:2], speed_m_s=0.0)
    hw = _hand()
    ctl = RigidTipPath(RigidTipPathConfig(), hw.hand)
    q = np.asarray(hw.plant.read().q_command, dtype=float)
    task = TipPathTask(shape_B=np.zeros((3, 3)), path_B=np.eye(3)[:2], speed_m_s=0.004)
    with pytest.raises(ConfigError, match="3 tips for a hand of 4"):
        ctl.reset(_observation(q, 0.0), task)


def test_the_yarn_shape_keeps_the_fingers_spread_and_closes_on_the_thumb() -> None:
    """Closer than the open hand's spread the fingertip domes touch each other; the shape
    keeps the spread and takes each tip YARN_SPAN of the way to the centre along the squeeze
    axis, and the square's frame lies in the spread and that axis."""
    from inhand.experiments.rigidity.world import build_rigidity_world
    from inhand.experiments.rigidity.yarn import yarn_task

    config = RigidityRunConfig(task="yarn")
    world = build_rigidity_world(config, config.object(), np.random.default_rng(0))
    hand = world.hand_world.hand
    q = np.asarray(world.hand_world.plant.read().q_command, dtype=float)
    tips = hand.tip_centres(q)
    task, X = yarn_task(config, world, tips)
    axis = X[:3, 1]
    moved = task.shape_B - tips
    np.testing.assert_allclose(np.cross(moved, axis), 0.0, atol=1e-12)  # along the axis only
    gap = (np.asarray(world.hand_world.center_B) - tips) @ axis
    np.testing.assert_allclose(moved @ axis, YARN_SPAN * gap, atol=1e-12)
    np.testing.assert_allclose(task.path_B @ X[:3, 2], 0.0, atol=1e-12)  # in the plane
    spread = np.linalg.norm(task.shape_B[0] - task.shape_B[1])
    assert spread == pytest.approx(np.linalg.norm(tips[0] - tips[1]), abs=1e-9)
