"""Differential inverse kinematics over a robot-only MuJoCo model, with ``mink``.

The fallback when a closed form does not apply: place several sites at once (e.g. all four
fingertips) by iterating mink's QP (position-only frame tasks, configuration limits, solver
``daqp``). A function of (model, q0, targets) with no hidden state; the model must be the
robot's own kinematic model (e.g. ``allegro_robot_model()``), never the simulated world.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mink
import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError, ModelError

__all__ = ["DiffIkResult", "solve_sites_ik"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class DiffIkResult:
    """The result of :func:`solve_sites_ik`.

    Attributes:
        q: joint positions, shape (model.nq,), inside the joint limits.
        converged: True when every site is within ``tol_m`` of its target.
        position_error_m: the largest site-to-target distance, m.
        iterations: QP iterations run.
    """

    q: FloatArray
    converged: bool
    position_error_m: float
    iterations: int


def _site_errors(data: mujoco.MjData, ids: list[int], targets: FloatArray) -> float:
    return float(np.max(np.linalg.norm(data.site_xpos[ids] - targets, axis=1)))


def solve_sites_ik(
    model: mujoco.MjModel,
    q0: ArrayLike,
    targets_W: Mapping[str, ArrayLike],
    *,
    iterations: int = 50,
    tol_m: float = 1e-5,
    dt: float = 1.0,
    damping: float = 1e-6,
) -> DiffIkResult:
    """Joint positions that bring each named site to its target position (orientation free).

    Each iteration solves mink's QP: one ``FrameTask`` per site (position cost 1, orientation
    cost 0) plus ``ConfigurationLimit``, then integrates the velocity over ``dt``. With only
    position limits ``dt`` just scales the velocity (the step is v dt); it matters if callers add
    velocity limits.

    Args:
        model: the robot's kinematic model; targets are in its world frame ({W} for
            ``allegro_robot_model()``).
        q0: start configuration, shape (model.nq,).
        targets_W: site name -> target position, m, shape (3,).
        iterations: maximum QP iterations (>= 1).
        tol_m: convergence threshold on every site's distance to its target, m.
        dt: integration time of each QP step, s.
        damping: Levenberg-Marquardt damping of the QP, rad^-2 scale of the task Hessian.

    Returns:
        The DiffIkResult (not converged: the best reached, never an exception).

    Raises:
        ModelError: a site name the model does not have (the message lists those it has).
        ConfigError: malformed input (shapes, non-finite values, non-positive settings).
    """
    q = np.asarray(q0, dtype=float)
    if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
        raise ConfigError(f"q0 must be {model.nq} finite numbers, got shape {q.shape}: {q0!r}")
    if iterations < 1 or not (tol_m > 0 and dt > 0 and damping >= 0):
        raise ConfigError(
            f"need iterations >= 1, tol_m > 0, dt > 0, damping >= 0; got {iterations}, "
            f"{tol_m}, {dt}, {damping}"
        )
    if not targets_W:
        raise ConfigError("targets_W is empty: give at least one site -> position")
    names = [model.site(i).name for i in range(model.nsite)]
    unknown = [s for s in targets_W if s not in names]
    if unknown:
        raise ModelError(f"model has no site {unknown}; its sites are {names}")
    targets = np.array([np.asarray(targets_W[s], dtype=float) for s in targets_W])
    if targets.shape != (len(targets_W), 3) or not np.all(np.isfinite(targets)):
        raise ConfigError(f"each target must be 3 finite numbers (m), got {dict(targets_W)!r}")

    configuration = mink.Configuration(model, q)
    tasks = []
    for site, p_W in zip(targets_W, targets, strict=True):
        task = mink.FrameTask(site, "site", position_cost=1.0, orientation_cost=0.0)
        task.set_target(mink.SE3.from_translation(p_W))
        tasks.append(task)
    limits = [mink.ConfigurationLimit(model)]
    ids = [names.index(s) for s in targets_W]
    error, n = _site_errors(configuration.data, ids, targets), 0
    while error >= tol_m and n < iterations:
        try:
            v = mink.solve_ik(configuration, tasks, dt, "daqp", damping=damping, limits=limits)
        except mink.NoSolutionFound:
            break
        configuration.integrate_inplace(v, dt)
        error, n = _site_errors(configuration.data, ids, targets), n + 1
    return DiffIkResult(
        q=configuration.q.copy(), converged=error < tol_m, position_error_m=error, iterations=n
    )
