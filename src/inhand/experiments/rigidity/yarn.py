"""``rigidity-yarn``: s3's yarn square (Sec. III.B.1, Fig. 4), the fingertips in free space.

s3 ties a soft yarn to the fingertips and moves them along a square; the yarn carries no load,
and the TRD of the fingertip pairs shows whether the rigid contact model keeps their distances.
Here the object of the scene is a marker nothing touches (``build_rigidity_world`` turns its
collisions off for this task), the fingertips go from the hand's open posture to the yarn's
shape, and :class:`~inhand.control.rigid_tips.RigidTipPath` moves that shape along the square.

The shape: every fingertip where the open hand has it, moved along the squeeze axis (from the
fingers' centroid to the thumb) ``yarn_span`` of the way to the grasp centre, so the fingers
keep their spread (closer, their domes touch each other). The square lies in the plane of the
fingers' spread and the squeeze axis, centred on the shape. There is no baseline: with
nothing held, the paper's fixed squeeze and the method command the same motion.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from inhand.control.interface import Status
from inhand.control.rigid_tips import RigidTipPath, RigidTipPathConfig, TipPathTask
from inhand.loop.phase import TickRecord, run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter

from .config import RigidityRunConfig
from .trajectories import square_path_mm
from .trial import Trial, finish, truth_row
from .world import RigidityWorld, build_rigidity_world

__all__ = ["YARN_SPAN", "run_yarn", "yarn_task"]

FloatArray = NDArray[np.float64]

YARN_SPAN = 0.5
"""How far along the squeeze axis each fingertip moves from the open hand to the grasp centre
(0: the open hand's shape, 1: all on the centre's plane)."""


def yarn_task(
    config: RigidityRunConfig, world: RigidityWorld, tips_open_B: FloatArray
) -> tuple[TipPathTask, FloatArray]:
    """The yarn's shape from the open hand's tip centres ``tips_open_B`` (m, 3), the square in
    the plane of the fingers' spread and the squeeze axis (module docstring), and the square's
    frame in B (4x4: x along the spread, y along the squeeze axis, at the shape's centroid)."""
    hw = world.hand_world
    names = [f.name for f in hw.hand.fingers]
    thumb = names.index("thumb") if "thumb" in names else len(names) - 1
    fingers = np.delete(tips_open_B, thumb, axis=0)
    axis = tips_open_B[thumb] - fingers.mean(axis=0)
    axis /= np.linalg.norm(axis)
    spread = fingers[0] - fingers[-1]  # across the fingers, made normal to the squeeze axis
    spread -= (spread @ axis) * axis
    spread /= np.linalg.norm(spread)
    along = (np.asarray(hw.center_B) - tips_open_B) @ axis
    shape = tips_open_B + YARN_SPAN * along[:, None] * axis
    square = square_path_mm(config.square_mm, centred=True) * 1e-3  # (n, 2), from the centre
    path = square[:, :1] * spread + square[:, 1:] * axis
    task = TipPathTask(
        shape_B=shape,
        path_B=path,
        speed_m_s=config.speed_mm_s * 1e-3,
        dwell_s=config.dwell_s,
        g_B=world.g_B,
    )
    X = np.eye(4)
    X[:3, 0], X[:3, 1], X[:3, 2], X[:3, 3] = spread, axis, np.cross(spread, axis), shape.mean(0)
    return task, X


def run_yarn(config: RigidityRunConfig, progress: Callable[[float], None] | None = None) -> Trial:
    """One yarn square on a fresh world: the rows of the path and its tail, as the rigidity
    runs record them (``tag_B`` is the fingertips' centroid here, ``path_B`` its square)."""
    world = build_rigidity_world(config, config.object(), np.random.default_rng(config.seed))
    hw = world.hand_world
    plant = hw.plant
    ctl = RigidTipPath(RigidTipPathConfig(), hw.hand)
    obs = plant.read()
    task, X_square = yarn_task(config, world, hw.hand.tip_centres(obs.q_command))
    ctl.reset(obs, task)
    trial = Trial(mode="method", crush_force_n=config.object().crush_force, world=world)
    trial.path_B = task.shape_B.mean(axis=0) + task.path_B
    trial.path_start_B = X_square
    t0 = plant.truth().t

    def record(tick: TickRecord) -> None:
        trial.rows.record(truth_row(world, tick, t0, tick.status.telemetry["tip_centroid_B"]))

    safety = SafetyFilter(
        SafetyConfig(q_lower=hw.hand.lower, q_upper=hw.hand.upper, max_step_rad=0.05),
        obs.q_command,
    )
    duration = ctl.config.shape_s + ctl.config.hold_s + ctl.path_duration_s + config.tail_s
    result = run_phase(plant, ctl, safety, control_dt=ctl.config.dt, duration_s=duration,
                       on_tick=record, progress=progress)  # fmt: skip
    trial.tick_wall_s.extend(result.tick_wall_s)
    faulted = result.status.code is Status.FAULT
    trial.failure = result.failure or (result.status.reason if faulted else "")
    return finish(trial, world)
