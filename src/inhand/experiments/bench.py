"""``inhand bench``: costs measured side by side in one run (never in timed tests)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import mujoco
import numpy as np

from inhand.errors import ConfigError
from inhand.experiments.registry import get_benchmark
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.run import run_trial
from inhand.experiments.reorient.world import ReorientWorld
from inhand.experiments.table import format_table
from inhand.sim.timing import bare_step_times_us

__all__ = ["bench_reorient", "run_bench"]


def bench_reorient(config: ReorientExperimentConfig | None = None) -> dict[str, float]:
    """Bare physics step vs the full closed loop on the same reorientation world.

    The trial runs as usual, but without the recorder in its rotation phase; when that phase
    starts the world's state is copied, and after the trial the copy is stepped bare (no sensors,
    estimation, controller or safety layer). Both are timed in this one process.
    """
    config = config or ReorientExperimentConfig()
    marks: dict[str, float] = {}
    snapshot: dict[str, mujoco.MjData] = {}

    def on_phase(phase: str, world: ReorientWorld) -> None:
        marks[phase] = time.perf_counter()
        marks[f"{phase}_sim"] = world.plant.time
        if phase == "rotate":
            d = mujoco.MjData(world.model)
            mujoco.mj_copyData(d, world.model, world.plant.data)
            snapshot["data"] = d

    outcome = run_trial(config, phase_hook=on_phase, record_rotation=False)
    if "rotate" not in marks or "hold" not in marks:
        raise ConfigError(f"the benchmark trial never rotated: {outcome.result.failure_reason}")
    world = outcome.world
    rot_wall = marks["hold"] - marks["rotate"]
    rot_sim = marks["hold_sim"] - marks["rotate_sim"]
    n_phys = max(1, round(rot_sim / world.plant.physics_dt))
    bare = bare_step_times_us(world.model, snapshot["data"], n_steps=min(5000, max(1000, n_phys)))
    ticks = np.asarray(outcome.rotate_tick_wall_s) * 1e6
    closed = rot_wall / n_phys * 1e6
    return {
        "bare_step_us": float(np.median(bare)),
        "closed_loop_step_us": float(closed),
        "overhead_ratio": float(closed / np.median(bare)),
        "controller_tick_p50_us": float(np.percentile(ticks, 50)),
        "controller_tick_p99_us": float(np.percentile(ticks, 99)),
        "real_time_factor": float(rot_sim / rot_wall),
        "physics_dt_s": world.plant.physics_dt,
        "control_dt_s": config.control_dt,
        "rotation_sim_s": float(rot_sim),
    }


def run_bench(name: str, *, json_path: Path | None = None) -> int:
    """Run a named benchmark, print its figures, optionally write them as JSON."""
    figures = get_benchmark(name)()
    print(format_table(["figure", "value"], [[k, v] for k, v in figures.items()]))
    if json_path is not None:
        json_path.parent.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json.dumps(figures, indent=2) + "\n")
        print(f"wrote {json_path}")
    return 0
