"""Timing of bare physics, for benchmarks (this package is the only one that steps MuJoCo)."""

from __future__ import annotations

import time
from collections.abc import Callable

import mujoco
import numpy as np

__all__ = ["bare_step_times_us", "step_with_times_us"]


def bare_step_times_us(
    model: mujoco.MjModel, data: mujoco.MjData, *, n_steps: int = 2000, chunk: int = 100
) -> np.ndarray:
    """Wall time per physics step (us) of ``mj_step`` alone, in chunks of ``chunk`` steps.

    Steps a private copy of ``data`` with its controls held: the same world with no sensors,
    estimation, controller or safety layer.
    """
    d = mujoco.MjData(model)
    mujoco.mj_copyData(d, model, data)
    out = []
    for _ in range(max(1, n_steps // chunk)):
        t0 = time.perf_counter()
        for _ in range(chunk):
            mujoco.mj_step(model, d)
        out.append((time.perf_counter() - t0) / chunk * 1e6)
    return np.asarray(out)


def step_with_times_us(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    after_step: Callable[[mujoco.MjData], object],
    *,
    n_steps: int = 2000,
    chunk: int = 100,
) -> np.ndarray:
    """Wall time per physics step (us) of ``mj_step`` followed by ``after_step(data)``.

    Steps a private copy of ``data`` like :func:`bare_step_times_us`, so the two figures are of
    the same world from the same state; the difference is the cost of ``after_step`` (e.g. a
    sensor's ``read``).
    """
    d = mujoco.MjData(model)
    mujoco.mj_copyData(d, model, data)
    out = []
    for _ in range(max(1, n_steps // chunk)):
        t0 = time.perf_counter()
        for _ in range(chunk):
            mujoco.mj_step(model, d)
            after_step(d)
        out.append((time.perf_counter() - t0) / chunk * 1e6)
    return np.asarray(out)
