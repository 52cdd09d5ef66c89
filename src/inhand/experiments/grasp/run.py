"""One grasp trial on any registered hand: close on the held-out object, let go, hold."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from inhand.control.grasp_acquisition import GraspAcquisition
from inhand.control.interface import Status
from inhand.control.tasks import GraspTask
from inhand.experiments.hand_world import HandWorld, build_hand_world, choose_object
from inhand.experiments.values import phase_starts, save_rows
from inhand.loop.phase import PhaseResult, TickRecord, run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.models.registry import get_hand
from inhand.sim.recorder import Recorder
from inhand.spatial.rotations import rotation_angle

from .config import GraspExperimentConfig
from .metrics import GraspMetrics, force_rms_error

__all__ = ["GraspTrial", "run_grasp_trial", "write_outputs"]


@dataclass
class GraspTrial:
    """A finished (or interrupted) trial: its rows, world, metrics and how it ended.

    Attributes:
        world: the hand world it ran in.
        recorder: one row per control tick (truth and telemetry).
        metrics: the figures, None when no hold was recorded.
        failure: why the procedure failed ("" when it ran to the end).
    """

    world: HandWorld
    recorder: Recorder
    metrics: GraspMetrics | None
    failure: str = ""


class _Phases:
    """Runs the grasp controller phase after phase on one world and records every tick."""

    def __init__(
        self,
        config: GraspExperimentConfig,
        world: HandWorld,
        progress: Callable[[float], None] | None,
    ) -> None:
        self.config = config
        self.world = world
        self.progress = progress
        self.recorder = Recorder()
        self.controller = GraspAcquisition(config.grasp, world.hand)
        self.safety = SafetyFilter(
            SafetyConfig(q_lower=world.hand.lower, q_upper=world.hand.upper, max_step_rad=0.05),
            world.plant.read().q_command,
        )
        self.phase = ""
        self.X_PO_release: np.ndarray | None = None

    def run(
        self, task: GraspTask, phase: str, duration_s: float, until: bool = False
    ) -> PhaseResult:
        self.phase = phase
        self.controller.reset(self.world.plant.read(), task)
        return run_phase(
            self.world.plant,
            self.controller,
            self.safety,
            control_dt=self.config.grasp.control_dt,
            duration_s=duration_s,
            on_tick=self._record,
            until=(lambda s: s.code is Status.HOLDING) if until else None,
            progress=self.progress,
        )

    def _record(self, tick: TickRecord) -> None:
        truth = self.world.plant.truth()
        row: dict[str, object] = {
            "t": truth.t,
            "phase": self.phase,
            "status": tick.status.code.value,
            "object_pos_P": truth.X_PO[:3, 3],
            "n_contacts": sum(truth.finger_in_contact.values()),
            "broken": truth.object_broken,
            "q_command": tick.command.q_target,
        }
        if self.X_PO_release is not None:
            R = truth.X_PO[:3, :3] @ self.X_PO_release[:3, :3].T
            row["object_motion_m"] = float(
                np.linalg.norm(truth.X_PO[:3, 3] - self.X_PO_release[:3, 3])
            )
            row["object_rotation_deg"] = float(np.degrees(rotation_angle(R)))
        tel = tick.status.telemetry
        for name, f in truth.finger_force_P.items():
            row[f"force_{name}_n"] = float(np.linalg.norm(f))
            if f"{name}_target_n" in tel:
                row[f"target_{name}_n"] = float(tel[f"{name}_target_n"])
        self.recorder.record(row)


def run_grasp_trial(
    config: GraspExperimentConfig,
    *,
    progress: Callable[[float], None] | None = None,
    keep: Callable[[GraspTrial], None] | None = None,
) -> GraspTrial:
    """Grasp, release the hand-over, hold; every expected failure is a reason in the result.

    Args:
        config: the trial's configuration.
        progress: called with simulated seconds as they pass (for a progress bar).
        keep: called with the trial as soon as its world exists (so a caller can write what
            was recorded if a later step raises).
    """
    wall0 = time.perf_counter()
    object_seq, sensor_seq = np.random.SeedSequence(config.seed).spawn(2)
    obj = choose_object(config.object_name, np.random.default_rng(object_seq))
    robot = get_hand(config.robot)
    world = build_hand_world(robot, obj, config.world, np.random.default_rng(sensor_seq))
    phases = _Phases(config, world, progress)
    trial = GraspTrial(world=world, recorder=phases.recorder, metrics=None)
    if keep is not None:
        keep(trial)
    task = world.grasp_task()
    grasp = phases.run(task, "grasp", config.grasp_time_limit_s, until=True)
    settled = grasp.status.code is Status.HOLDING
    t_hold = world.plant.time if settled else float("nan")
    trial.failure = _grasp_failure(config, world, grasp, settled)
    if not trial.failure:
        phases.X_PO_release = world.plant.truth().X_PO.copy()
        world.plant.release_object()
        hold = phases.run(task, "hold", config.hold_s)
        if hold.failure:
            trial.failure = f"simulation failed while holding: {hold.failure}"
    trial.metrics = _metrics(phases, settled, t_hold, time.perf_counter() - wall0)
    return trial


def _grasp_failure(
    config: GraspExperimentConfig, world: HandWorld, r: PhaseResult, settled: bool
) -> str:
    """Why the hand-over cannot be let go ("" when it can: settled, or every finger touching)."""
    if r.failure:
        return f"simulation failed while grasping: {r.failure}"
    n = int(r.status.telemetry.get("fingers_in_contact", 0.0))
    if settled or n == len(world.hand.fingers):
        return ""
    return (
        f"no settled grasp within {config.grasp_time_limit_s:g} s "
        f"({n} of {len(world.hand.fingers)} fingers touching; "
        f"{r.status.reason or r.status.code.value})"
    )


def _metrics(phases: _Phases, settled: bool, t_hold: float, wall_s: float) -> GraspMetrics | None:
    rec = phases.recorder
    hold = np.array(rec.strings("phase")) == "hold"
    if not hold.any():
        return None
    fingers = phases.world.hand.finger_names
    forces = np.column_stack([rec.column(f"force_{f}_n") for f in fingers])
    targets = np.column_stack(
        [
            rec.column(f"target_{f}_n") if f"target_{f}_n" in rec else np.full(len(rec), np.nan)
            for f in fingers
        ]
    )
    motion = rec.column("object_motion_m")[hold]
    last = len(rec) - 1
    return GraspMetrics(
        grasp_settled=settled,
        time_to_hold_s=t_hold,
        fingers=len(fingers),
        fingers_touching=int(rec.column("n_contacts")[last]),
        object_motion_mm=float(np.max(motion) * 1e3),
        object_final_motion_mm=float(motion[-1] * 1e3),
        object_rotation_deg=float(rec.column("object_rotation_deg")[last]),
        force_rms_error_n=force_rms_error(forces[hold], targets[hold]),
        peak_force_n=float(np.nanmax(forces)),
        broken=bool(np.any(rec.column("broken") > 0)),
        sim_time_s=float(rec.column("t")[last]),
        wall_time_s=wall_s,
    )


def write_outputs(
    trial: GraspTrial, f_desired_n: float, out_dir: Path, *, title: str = "grasp"
) -> list[str]:
    """Write the rows (``trajectory.npz``) and the finger forces (``forces.png``, titled
    ``title``); their names."""
    from inhand.viz.plots import ForcesFigure, plot_finger_forces

    rec = trial.recorder
    written = save_rows(rec, out_dir)
    if not written:
        return []
    t, starts = phase_starts(rec)
    names = trial.world.hand.finger_names
    figure = ForcesFigure(
        title=title,
        t_s=t,
        forces_n={f: rec.column(f"force_{f}_n") for f in names},
        f_nominal_n=f_desired_n,
        targets_n={f: rec.column(f"target_{f}_n") for f in names if f"target_{f}_n" in rec},
        phases=starts,
    )
    plot_finger_forces(figure, out_dir / "forces.png")
    return [*written, "forces.png"]
