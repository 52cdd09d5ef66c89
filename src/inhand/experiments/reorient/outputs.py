"""What a reorientation trial writes besides ``results.json``: its rows and its two figures.

The figures' data are built here (:func:`rotation_figure`, :func:`forces_figure`) from the
recorded rows, so a test reads what was drawn. ``trajectory.npz``'s keys and units are listed
in docs/reorient.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from inhand.experiments.values import phase_starts, save_rows
from inhand.sim.recorder import Recorder
from inhand.viz.plots import ForcesFigure, RotationFigure, plot_finger_forces, plot_rotation

from .config import ReorientExperimentConfig, axis_label
from .metrics import SUCCESS_BAND, SUCCESS_OFF_AXIS_DEG
from .run import TrialOutcome

__all__ = ["forces_figure", "rotation_figure", "run_title", "success_band_deg", "write_outputs"]


def run_title(config: ReorientExperimentConfig, robot: str, object_name: str) -> str:
    """The figures' title: experiment, robot, object, axis u, gamma, feedback, seed."""
    return (
        f"reorient: {robot} hand, {object_name}, axis u = {axis_label(config.axis_W)}, "
        f"gamma = {config.angle_deg:g} deg, "
        f"feedback {config.feedback.value}, seed {config.seed}"
    )


def success_band_deg(goal_deg: float) -> tuple[float, float]:
    """The achieved angles that pass (:data:`~.metrics.SUCCESS_BAND` of gamma), low to high, deg."""
    a, b = (f * goal_deg for f in SUCCESS_BAND)
    return (min(a, b), max(a, b))


def _title(outcome: TrialOutcome) -> str:
    name = str(outcome.result.object.get("name", outcome.result.config.object_name))
    return run_title(outcome.result.config, outcome.world.hand.name, name)


def _column_or_nan(rec: Recorder, key: str) -> np.ndarray:
    return rec.column(key) if key in rec else np.full(len(rec), np.nan)


def rotation_figure(outcome: TrialOutcome) -> RotationFigure | None:
    """What ``rotation.png`` draws (None without a rotation phase): the achieved angle (truth),
    through the rotation and the final hold, the touch estimate and the command (rotation only),
    signed like gamma; the band and the off-axis limit of the success criterion."""
    rec, cfg = outcome.recorder, outcome.result.config
    if not len(rec):
        return None
    rot = np.array(rec.strings("phase")) == "rotate"
    if not rot.any():
        return None
    # truth through the rotation and the final hold (NaN before the rotation starts)
    series = {"achieved (truth)": rec.column("achieved_deg")}
    if "estimated_angle_deg" in rec:
        fused = "surface_normal_angle_deg" in rec
        label = "estimated (odometry + surface normals)" if fused else "estimated (touch odometry)"
        series[label] = rec.column("estimated_angle_deg")
        if fused:
            series["touch odometry"] = _column_or_nan(rec, "odometry_angle_deg")
            series["surface-normal cue"] = _column_or_nan(rec, "surface_normal_angle_deg")
    if "commanded_angle_deg" in rec:
        series["commanded"] = rec.column("commanded_angle_deg")
    off_axis = {"off-axis (truth)": rec.column("off_axis_deg")}
    if "estimated_off_axis_deg" in rec:
        off_axis["off-axis (touch odometry)"] = rec.column("estimated_off_axis_deg")
    return RotationFigure(
        title=_title(outcome),
        t_s=rec.column("t"),
        series_deg=series,
        goal_deg=cfg.angle_deg,
        band_deg=success_band_deg(cfg.angle_deg),
        off_axis_deg=off_axis,
        off_axis_limit_deg=SUCCESS_OFF_AXIS_DEG,
        judged_at_s=float(rec.column("t")[np.flatnonzero(rot)[-1]]),
    )


def forces_figure(outcome: TrialOutcome) -> ForcesFigure:
    """What ``forces.png`` draws: each finger's force and its own target, the nominal f_d."""
    rec, cfg = outcome.recorder, outcome.result.config
    names = outcome.world.hand.finger_names
    t, starts = phase_starts(rec)
    return ForcesFigure(
        title=_title(outcome),
        t_s=t,
        forces_n={f: rec.column(f"force_{f}_n") for f in names},
        f_nominal_n=cfg.controller.keeping.f_desired_n,
        targets_n={f: rec.column(f"target_{f}_n") for f in names if f"target_{f}_n" in rec},
        phases=starts,
    )


def write_outputs(outcome: TrialOutcome, out_dir: Path) -> list[str]:
    """Write the recorded rows (``trajectory.npz``) and the plots into ``out_dir``; their names.

    (``results.json`` is the skeleton's: :func:`~inhand.experiments.skeleton.run_experiment`.)
    """
    written = save_rows(outcome.recorder, out_dir)
    if not written:
        return []
    plot_finger_forces(forces_figure(outcome), out_dir / "forces.png")
    written.append("forces.png")
    rotation = rotation_figure(outcome)
    if rotation is not None:
        plot_rotation(rotation, out_dir / "rotation.png")
        written.append("rotation.png")
    return written
