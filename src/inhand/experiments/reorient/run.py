"""One reorientation trial: grasp, hand-over release, s1 rotation, final hold; then metrics."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from inhand.control.circular_reorientation import CircularReorientation
from inhand.control.grasp_acquisition import GraspAcquisition
from inhand.control.interface import Controller, Status
from inhand.control.tasks import ReorientTask
from inhand.experiments.results import ExperimentResult
from inhand.loop.phase import PhaseResult, TickRecord, run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.sim.recorder import Recorder
from inhand.spatial.rotations import normalize_axis

from .config import ReorientExperimentConfig
from .metrics import (
    ReorientMetrics,
    force_rms_error,
    goal_missed_reason,
    rotation_about_axis,
    success,
)
from .world import ReorientWorld, TrialHost, open_trial_plant, trial_world

__all__ = ["TrialOutcome", "run_trial"]

EXPERIMENT = "reorient"
_BEFORE_ROTATION = ("grasp", "settle")
"""Phases recorded before the rotation starts (their rotation angles are NaN)."""


@dataclass
class TrialOutcome:
    """A finished trial: its result document and its recorded rows."""

    result: ExperimentResult
    recorder: Recorder
    metrics: ReorientMetrics | None
    world: ReorientWorld
    rotate_tick_wall_s: list[float]
    rotate_tick_cpu_s: list[float] = dataclasses.field(default_factory=list)
    """The rotation's ticks' thread CPU time, s (:attr:`PhaseResult.tick_cpu_s`)."""
    error: Exception | None = None
    """An unexpected exception inside the trial (its rows and result are kept)."""
    procedure_failure: str = ""
    """Why the trial's procedure failed ("" when it ran to the end; a missed goal is not one)."""


class _Trial:
    """Runs one trial's phases on ``host.plant``, recording every tick with ``host.truth()``."""

    def __init__(
        self,
        config: ReorientExperimentConfig,
        world: ReorientWorld,
        host: TrialHost,
        progress: Callable[[float], None] | None,
        on_physics: Callable[[], None] | None,
        on_phase: Callable[[str, ReorientWorld], None] | None = None,
    ) -> None:
        self.on_phase = on_phase
        self.record = True
        self.axis_W = normalize_axis(config.axis_W)
        self.config = config
        self.world = world
        self.host = host
        self.recorder = Recorder()
        self.progress = progress
        self.on_physics = on_physics
        plant = host.plant
        self.safety = SafetyFilter(
            SafetyConfig(q_lower=world.hand.lower, q_upper=world.hand.upper, max_step_rad=0.05),
            plant.read().q_command,
        )
        self.phase = ""
        self.R_PO_0 = np.eye(3)
        self.tick_walls: list[float] = []
        self.tick_cpus: list[float] = []
        self.grasp_settled = False
        self.grasp = GraspAcquisition(config.grasp, world.hand)
        self.reorient = CircularReorientation(config.controller, world.hand)

    def run(
        self,
        controller: Controller,
        task: object,
        phase: str,
        duration_s: float,
        until: Callable[..., bool] | None = None,
    ) -> PhaseResult:
        self.phase = phase
        if self.on_phase is not None:
            self.on_phase(phase, self.world)
        obs = self.host.plant.read()
        controller.reset(obs, task)  # type: ignore[arg-type]
        result = run_phase(
            self.host.plant,
            controller,
            self.safety,
            control_dt=self.config.control_dt,
            duration_s=duration_s,
            on_tick=self._record,
            until=until,
            progress=self.progress,
        )
        if phase == "rotate":
            self.tick_walls.extend(result.tick_wall_s)
            self.tick_cpus.extend(result.tick_cpu_s)
        return result

    def _record(self, tick: TickRecord) -> None:
        if not self.record:
            if self.on_physics is not None:
                self.on_physics()
            return
        truth = self.host.truth()
        if self.phase in _BEFORE_ROTATION:  # no rotation yet: nothing to measure it from
            achieved, off_axis = float("nan"), float("nan")
        else:
            achieved, off_axis = rotation_about_axis(self.R_PO_0, truth.X_PO[:3, :3], self.axis_W)
        row: dict[str, object] = {
            "t": truth.t,
            "phase": self.phase,
            "status": tick.status.code.value,
            "achieved_deg": achieved,
            "off_axis_deg": off_axis,
            "object_pos_P": truth.X_PO[:3, 3],
            "n_contacts": sum(truth.finger_in_contact.values()),
            "broken": truth.object_broken,
            "q_command_rad": tick.command.q_target,
            "q_measured_rad": tick.observation.joints.q,
        }
        for name, f in truth.finger_force_P.items():
            row[f"force_{name}_n"] = float(np.linalg.norm(f))
            row[f"slip_speed_{name}_m_s"] = truth.finger_slip_speed[name]
        tel = tick.status.telemetry
        for key in ("odometry_slip_m", "odometry_residual_m_s", "odometry_residual_lp_m_s"):
            if key in tel:
                row[key] = float(np.asarray(tel[key]))
        for key in (
            "estimated_angle",
            "odometry_angle",
            "commanded_angle",
            "estimated_off_axis",
            "surface_normal_angle",
        ):
            if f"{key}_rad" in tel:  # every rotation angle in the rows is in degrees
                row[f"{key}_deg"] = float(np.degrees(np.asarray(tel[f"{key}_rad"])))
        for key in ("estimate_flagged", "odometry_share"):
            if key in tel:
                row[key] = float(np.asarray(tel[key]))
        for name in truth.finger_force_P:
            if f"{name}_target_n" in tel:
                row[f"target_{name}_n"] = float(np.asarray(tel[f"{name}_target_n"]))
        self.recorder.record(row)
        if self.on_physics is not None:
            self.on_physics()


def run_trial(
    config: ReorientExperimentConfig,
    *,
    progress: Callable[[float], None] | None = None,
    frame_hook: Callable[[ReorientWorld], Callable[[], None]] | None = None,
    phase_hook: Callable[[str, ReorientWorld], None] | None = None,
    record_rotation: bool = True,
) -> TrialOutcome:
    """Run one trial; every failure becomes ``status="failed"`` with a reason.

    An unexpected exception after the world is built is caught too: the result says
    "internal error", the rows recorded so far are kept, and the exception is in
    ``TrialOutcome.error`` for the caller to re-raise after writing its files.

    Args:
        config: the trial's configuration.
        progress: called with simulated seconds as they pass (for a progress bar).
        frame_hook: given the world, returns a callable run every control tick (video capture).
        phase_hook: called with the phase name and the world as each phase starts, and with
            "end" after the last (benchmarks).
        record_rotation: False skips the per-tick truth rows of the rotation phase (benchmarks
            time the closed loop without the recorder; the metrics are then missing).
    """
    wall0 = time.perf_counter()
    world = trial_world(config)
    hook = frame_hook(world) if frame_hook else None
    failure = ""
    rotate: PhaseResult | None = None
    error: Exception | None = None
    with open_trial_plant(config, world) as host:
        trial = _Trial(config, world, host, progress, hook, phase_hook)
        try:
            failure = _grasp_and_release(trial)
            if not failure:
                failure, rotate = _rotate_and_hold(trial, record_rotation)
        except Exception as exc:  # keep what was recorded; the caller decides how to report it
            error = exc
            failure = failure or f"internal error: {type(exc).__name__}: {exc}"
    if phase_hook is not None:
        phase_hook("end", world)
    final_status = rotate.status.code.value if rotate is not None else ""
    metrics = _metrics(config, trial, rotate, final_status, time.perf_counter() - wall0)
    link = host.link_metrics()  # the whole run's link, kept when the host closed
    return _outcome(config, trial, world.obj.describe(), metrics, failure, error, link)


def _outcome(
    config: ReorientExperimentConfig,
    trial: _Trial,
    obj: dict[str, object],
    metrics: ReorientMetrics | None,
    failure: str,
    error: Exception | None,
    link_metrics: Mapping[str, object],
) -> TrialOutcome:
    goal = "" if failure or metrics is None or metrics.success else goal_missed_reason(metrics)
    result = ExperimentResult(
        experiment=EXPERIMENT,
        status="failed" if failure or goal else "ok",
        failure_reason=failure or goal,
        seed=config.seed,
        config=config,
        object=obj,
        metrics={**(dataclasses.asdict(metrics) if metrics else {}), **link_metrics},
    )
    return TrialOutcome(
        result=result,
        recorder=trial.recorder,
        metrics=metrics,
        world=trial.world,
        rotate_tick_wall_s=trial.tick_walls,
        rotate_tick_cpu_s=trial.tick_cpus,
        error=error,
        procedure_failure=failure,
    )


def _grasp_and_release(trial: _Trial) -> str:
    """Grasp the held-out object, let the hand-over go, check it holds; the failure or ""."""
    config, host, hand = trial.config, trial.host, trial.world.hand
    task = trial.world.grasp_task()
    r = trial.run(
        trial.grasp,
        task,
        "grasp",
        config.handover.grasp_time_limit_s,
        until=lambda s: s.code is Status.HOLDING,
    )
    trial.grasp_settled = r.status.code is Status.HOLDING
    n_touching = int(r.status.telemetry.get("fingers_in_contact", 0.0))
    touching = n_touching == len(hand.fingers)
    if r.failure:
        return f"simulation failed while grasping: {r.failure}"
    if not trial.grasp_settled and not (config.handover.release_at_time_limit and touching):
        return (
            f"no settled grasp within {config.handover.grasp_time_limit_s:g} s "
            f"({n_touching} of {len(hand.fingers)} fingers touching; "
            f"{r.status.reason or r.status.code.value})"
        )
    p_before = host.truth().X_PO[:3, 3].copy()
    host.action("release_object")
    r = trial.run(trial.grasp, task, "settle", config.handover.release_settle_s)
    moved = float(np.linalg.norm(host.truth().X_PO[:3, 3] - p_before))
    if r.failure:
        return f"simulation failed after release: {r.failure}"
    if moved > config.handover.release_max_motion_m:
        return f"grasp unstable after release: the object moved {moved * 1e3:.1f} mm"
    return ""


def _rotate_and_hold(trial: _Trial, record_rotation: bool) -> tuple[str, PhaseResult]:
    """The s1 rotation, then the final hold; the first failure (or "") and the rotation."""
    config = trial.config
    trial.R_PO_0 = trial.host.truth().X_PO[:3, :3].copy()
    task = ReorientTask(
        axis_W=np.asarray(config.axis_W),
        angle_rad=np.radians(config.angle_deg),
        point_W=None if config.point_W is None else np.asarray(config.point_W),
    )
    trial.record = record_rotation
    rotate = trial.run(trial.reorient, task, "rotate", config.time_limit_s)
    trial.record = True
    failure = ""
    if rotate.failure:
        failure = f"simulation failed while rotating: {rotate.failure}"
    elif rotate.timed_out:
        failure = f"rotation did not finish within {config.time_limit_s:.1f} s"
    elif rotate.status.code is not Status.DONE:
        failure = f"{rotate.status.code.value}: {rotate.status.reason}"
    hold = trial.run(
        trial.grasp,
        trial.world.grasp_task(),
        "hold",
        config.handover.final_hold_s,
    )
    if hold.failure and not failure:
        failure = f"simulation failed in the final hold: {hold.failure}"
    return failure, rotate


def _column_or_nan(rec: Recorder, key: str) -> np.ndarray:
    return rec.column(key) if key in rec else np.full(len(rec), np.nan)


def _metrics(
    config: ReorientExperimentConfig,
    trial: _Trial,
    rotate: PhaseResult | None,
    final_status: str,
    wall_s: float,
) -> ReorientMetrics | None:
    rec = trial.recorder
    if rotate is None or len(rec) == 0:
        return None
    rot = np.array(rec.strings("phase")) == "rotate"
    if not rot.any():
        return None
    fingers = trial.world.hand.finger_names
    forces = np.column_stack([rec.column(f"force_{f}_n") for f in fingers])
    targets = np.column_stack([_column_or_nan(rec, f"target_{f}_n") for f in fingers])
    slip = np.column_stack([rec.column(f"slip_speed_{f}_m_s") for f in fingers])
    t = rec.column("t")
    last, last_rot = len(rec) - 1, int(np.flatnonzero(rot)[-1])
    t_rot = t[rot]
    rotation_time = float(t_rot[-1] - t_rot[0]) if t_rot.size > 1 else 0.0
    pos = rec.column("object_pos_P")
    displacement = np.linalg.norm(pos[last] - pos[last_rot])
    broken = bool(np.any(rec.column("broken") > 0))
    dropped = bool(rec.column("n_contacts")[last] < 2 or displacement > 0.03)
    achieved_deg = float(rec.column("achieved_deg")[last_rot])
    off_deg = float(rec.column("off_axis_deg")[last_rot])
    achieved_after_hold = float(rec.column("achieved_deg")[last])
    off_after_hold = float(rec.column("off_axis_deg")[last])
    return ReorientMetrics(
        commanded_angle_deg=config.angle_deg,
        achieved_angle_deg=achieved_deg,
        achieved_angle_end_of_rotation_deg=achieved_deg,
        achieved_angle_after_hold_deg=achieved_after_hold,
        off_axis_deg=off_deg,
        off_axis_after_hold_deg=off_after_hold,
        dropped=dropped,
        broken=broken,
        force_rms_error_n=force_rms_error(forces[rot], targets[rot]),
        force_rms_error_nominal_n=force_rms_error(
            forces[rot], config.controller.keeping.f_desired_n
        ),
        estimated_angle_deg=float(_column_or_nan(rec, "estimated_angle_deg")[last_rot]),
        odometry_angle_deg=float(_column_or_nan(rec, "odometry_angle_deg")[last_rot]),
        surface_normal_angle_deg=float(_column_or_nan(rec, "surface_normal_angle_deg")[last_rot]),
        estimate_flagged=bool(_column_or_nan(rec, "estimate_flagged")[last_rot] > 0),
        rotation_rate_deg_s=achieved_deg / rotation_time if rotation_time > 0 else 0.0,
        peak_force_n=float(np.nanmax(forces)),
        max_slip_mm=float(np.max(np.sum(slip[rot], axis=0) * config.control_dt) * 1e3),
        sim_time_s=float(t[last]),
        wall_time_s=wall_s,
        rotation_time_s=rotation_time,
        controller_status=final_status,
        grasp_settled=trial.grasp_settled,
        achieved_fraction=achieved_deg / config.angle_deg,
        success=success(config.angle_deg, achieved_deg, off_deg, dropped, broken),
    )
