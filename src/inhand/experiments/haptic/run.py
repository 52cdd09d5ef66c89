"""One haptic trial: script the pair of hands, track the object from the wrist wrenches, measure.

The estimators run in this loop on what a real robot has: the wrist F/T readings, the encoders
through the arms' forward kinematics (Eq. 8) and, for ``dual``, the object pose at t0 once, as
the paper's initial vision estimate (here taken from Truth at t0: the paper's motion capture at
t0 = 36 s plays that role). Truth is read otherwise only for the metrics and plots.

- rolling (s5 Sec. 2.2): the object's orientation from hand 1's wrench alone, Eqs. 4-6:
  ``theta_3 = theta_H + theta_2 - pi/2`` (hand 1 touches side a1a2, whose direction is the
  contact tangent; ``theta_2`` from :func:`object_orientation_from_tangent`).
- dual (s5 Sec. 4-5): per hand Algorithm 1 from t0 with Eq. 13's covariance (the hand's own
  wrench covariance, Eq. 11), the propagated variance of alpha_h0 and the measured contact
  model error (creep along the side, see :func:`contact_model_residuals`), fused by Eq. 14.

**Time alignment.** MuJoCo computes positions of bodies (``xpos``), sensors and contact forces
in the physics step's forward pass, before it integrates: after a step, everything read from them
describes the state one physics step *before* ``data.time``, while ``qpos`` (what the encoders
read) is at ``data.time``. So a Truth row at tick t describes t - dt, and an F/T reading time
stamped t_s (sampled 1 ms before delivery) describes t_s - dt: 2 ms behind the encoders in all
(measured here: pairing the wrench with the hand pose 2 ms earlier removed the slow part of the
alpha error, and the object's error normal to its sides dropped from ~45 um to ~3 um at 90
mm/s once Truth was read at t - dt). Each estimate is therefore formed at the state time of its
wrench, with the hand pose interpolated there, and compared with Truth interpolated there.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inhand.control.dual_arm_rolling import (
    DualArmRolling,
    DualArmRollingConfig,
    DualArmRollingTask,
    PairKeyframe,
)
from inhand.errors import ConfigError, SensorError
from inhand.estimation.gaussian_fusion import fuse_hand_estimates
from inhand.estimation.haptic_tracking import (
    HandPoseEstimate,
    HapticTrackInit,
    estimate_object_pose,
    init_haptic_track,
    track_object_pose,
)
from inhand.estimation.wrench_contact import (
    estimate_circular_contact,
    object_orientation_from_tangent,
)
from inhand.experiments.results import ExperimentResult
from inhand.loop.phase import TickRecord, run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.sensors.readings import Wrench
from inhand.sensors.wrist_ft import planar_wrench
from inhand.sim.recorder import Recorder
from inhand.spatial.se2 import wrap_angle

from .config import HapticConfig
from .metrics import orientation_metrics, tracking_metrics
from .world import (
    HAND_KEYS,
    HapticWorld,
    build_world,
    hand_poses,
    planar_covariance,
    truth_object_pose,
)

__all__ = [
    "HapticOutcome",
    "build_task",
    "contact_model_residuals",
    "interpolate_poses",
    "pose_between",
    "run_trial",
    "write_outputs",
]

#: Side offset of Eq. 6 per hand: hand 1 touches a1a2 (tangent = +y of the object), hand 2
#: touches a3a4 (tangent = -y).
_SIDE_OFFSET_RAD = (-0.5 * math.pi, 0.5 * math.pi)
#: Done criteria of the issue (dual): fused RMS, NEES fraction; (rolling): orientation RMS.
DUAL_CRITERIA = {
    "position_rms_error_mm": 1.0,
    "orientation_rms_error_deg": 0.5,
    "nees_in_interval_fraction": 0.9,
}
ROLLING_CRITERION_DEG = 0.5


def build_task(config: HapticConfig) -> DualArmRollingTask:
    """The scripted pair motion of ``config.mode`` (see :class:`HapticConfig`)."""
    x, y, th = config.object_pose_W
    r0 = config.robot.hand_radius_m
    contact = config.object_width_m + 2.0 * r0
    open_sep = contact + 2.0 * config.open_gap_m
    squeeze_sep = contact - 0.02  # a lower bound only: the squeeze force sets the separation
    F = config.squeeze_n
    c0 = (x, y)

    def kf(t: float, **kw: object) -> PairKeyframe:
        base: dict[str, object] = {
            "center_W": c0,
            "angle_rad": th,
            "separation_m": squeeze_sep,
            "squeeze_n": F,
        }
        base.update(kw)
        return PairKeyframe(t_s=t, **base)  # type: ignore[arg-type]

    frames = [
        kf(0.0, separation_m=open_sep, squeeze_n=0.0),
        kf(0.6 * config.close_s, separation_m=contact + 0.004, squeeze_n=0.3 * F),
        kf(config.close_s),
        kf(config.t0_s),
    ]
    t = config.t0_s
    if config.mode == "rolling":
        u = np.array([math.cos(th), math.sin(th)])
        h1 = np.array(c0) - 0.5 * contact * u
        for phi_deg in (config.roll_deg, -config.roll_deg, 0.0):
            phi = th + math.radians(phi_deg)
            c = h1 + 0.5 * contact * np.array([math.cos(phi), math.sin(phi)])
            t += config.roll_s
            frames.append(kf(t, center_W=(float(c[0]), float(c[1])), angle_rad=phi, pivot=1))
        t += config.close_s
        frames.append(kf(t, separation_m=open_sep, squeeze_n=0.0))
    else:
        dx, dy = (v * 1e-3 for v in config.translate_mm)
        rot, s = math.radians(config.rotate_deg), config.shear_mm * 1e-3
        moved = (x + dx, y + dy)
        legs: list[dict[str, object]] = [
            {"center_W": moved},
            {"center_W": moved, "angle_rad": th + rot},
            {"center_W": moved, "angle_rad": th + rot, "shear_m": s},
            {"center_W": moved, "angle_rad": th - 0.5 * rot, "shear_m": -0.5 * s},
            {},
        ]
        for leg in legs:
            t += config.leg_s
            frames.append(kf(t, **leg))
    frames.append(dataclasses.replace(frames[-1], t_s=config.duration_s))
    return DualArmRollingTask(keyframes=tuple(frames))


@dataclass
class HapticOutcome:
    """A finished trial: its result document, recorded rows and world."""

    result: ExperimentResult
    recorder: Recorder
    world: HapticWorld
    config: HapticConfig
    tracker_wall_s: list[float] = field(default_factory=list)
    error: Exception | None = None


def interpolate_poses(t_rows: np.ndarray, poses: np.ndarray, t_query: np.ndarray) -> np.ndarray:
    """Poses [x, y, theta] (n, 3) at times t_rows, linearly interpolated at t_query (m,).

    The angle is unwrapped before and wrapped to (-pi, pi] after; queries outside the rows are
    clamped to the first / last row.
    """
    P = np.array(poses, dtype=float, ndmin=2)
    th = np.unwrap(P[:, 2])
    out = np.column_stack(
        [np.interp(t_query, t_rows, P[:, j]) for j in range(2)] + [np.interp(t_query, t_rows, th)]
    )
    out[:, 2] = wrap_angle(out[:, 2])
    return out


def pose_between(t0: float, X0: np.ndarray, t1: float, X1: np.ndarray, t_q: float) -> np.ndarray:
    """:func:`interpolate_poses` for two rows and one query, in floats (the tracker's hot
    path: it pairs every wrench with the hand pose at its state time)."""
    s = min(max((t_q - t0) / (t1 - t0), 0.0), 1.0) if t1 > t0 else 1.0
    x0, y0, th0 = np.asarray(X0, dtype=float).tolist()
    x1, y1, th1 = np.asarray(X1, dtype=float).tolist()
    th1 = th0 + float(wrap_angle(th1 - th0))  # unwrapped
    return np.array(
        [x0 + s * (x1 - x0), y0 + s * (y1 - y0), float(wrap_angle(th0 + s * (th1 - th0)))]
    )


class _Tracker:
    """Per tick: the haptic estimates from readings + encoders; the truth row beside them."""

    def __init__(self, config: HapticConfig, world: HapticWorld) -> None:
        self.config = config
        self.world = world
        self.recorder = Recorder()
        self.r0 = config.robot.hand_radius_m
        self.sigma_W = [planar_covariance(c) for c in world.ft_configs]
        a = math.radians(config.floor_angle_std_deg)
        self.floor = np.array([0.0, 0.0, a * a])
        #: a MuJoCo reading's state lags its time stamp by one physics step (module docstring)
        self.state_lag_s = world.plant.physics_dt
        # a wrench describes the state delay + lag before its stamp; the poses it is paired with
        # are interpolated within the last tick, so that must reach back that far
        reach_s = max(c.delay_s for c in world.ft_configs) + self.state_lag_s
        if config.control_dt + 1e-12 < reach_s:
            raise ConfigError(
                f"control_dt {config.control_dt} s is shorter than the F/T delay plus one physics "
                f"step ({reach_s} s): the tracker could not align a wrench with its hand pose"
            )
        self.inits: list[HapticTrackInit | None] = [None, None]
        self.init_samples: list[list[tuple[np.ndarray, float]]] = [[], []]
        self.init_failed = ""
        self.walls: list[float] = []
        self.prev: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None

    def wrench(self, reading: object) -> tuple[np.ndarray, float, float] | None:
        """(f_H, tau_H, state time) of a valid F/T reading, else None."""
        if not isinstance(reading, Wrench) or not reading.valid:
            return None
        f, tau = planar_wrench(reading)
        return f, tau, float(reading.t) - self.state_lag_s

    def at(self, t_q: float, t: float, X_now: np.ndarray, which: int) -> np.ndarray:
        """Hand pose (which = 0, 1) or truth object pose (which = 2) at time t_q in the last
        tick interval; hand poses are at tick times, truth at tick time - state lag."""
        if self.prev is None:
            return X_now
        t_prev, X_prev = self.prev[0], self.prev[1 + which]
        lag = self.state_lag_s if which == 2 else 0.0
        return pose_between(t_prev - lag, np.asarray(X_prev), t - lag, X_now, t_q)

    def __call__(self, tick: TickRecord) -> None:
        cfg, plant = self.config, self.world.plant
        obs = tick.observation
        truth = plant.truth()
        t = obs.t
        if cfg.slip_at_s is not None:
            on = cfg.slip_at_s <= t < cfg.slip_at_s + cfg.shove_duration_s
            theta = truth_object_pose(truth)[2]
            f = (
                cfg.shove_n * np.array([-math.sin(theta), math.cos(theta), 0.0])
                if on
                else np.zeros(3)
            )
            plant.apply_object_wrench(np.concatenate([f, np.zeros(3)]))
        X_WH = hand_poses(self.world.arms, np.asarray(obs.joints.q))
        X_truth = truth_object_pose(truth)
        row: dict[str, object] = {
            "t": t,
            "truth_pose": X_truth,
            "truth_t": float(truth.t) - self.state_lag_s,
            "status": tick.status.code.value,
            "separation_m": float(
                np.asarray(tick.status.telemetry.get("separation_measured_m", np.nan))
            ),
        }
        t_wall = time.perf_counter()
        wrenches = [self.wrench(obs.readings.get(f"{k}_ft")) for k in HAND_KEYS]
        estimates: list[HandPoseEstimate] = []
        for i, key in enumerate(HAND_KEYS):
            row[f"{key}_pose"] = X_WH[i]
            row[f"{key}_contact_truth"] = bool(truth.finger_in_contact[key])
            row[f"{key}_slip_speed_m_s"] = float(truth.finger_slip_speed[key])
            w = wrenches[i]
            theta_h = np.nan
            if w is not None:
                row[f"{key}_f_H"], row[f"{key}_tau_H"] = w[0], w[1]
                row[f"{key}_wrench_t"] = w[2]
                c = estimate_circular_contact(w[0], w[1], self.r0, min_force_n=cfg.contact_force_n)
                if c.valid:  # s5 Eq. 6 with the hand where the wrench was
                    theta_h = float(
                        wrap_angle(
                            self.at(w[2], t, X_WH[i], i)[2]
                            + object_orientation_from_tangent(c.t_H)
                            + _SIDE_OFFSET_RAD[i]
                        )
                    )
            row[f"{key}_theta_haptic"] = theta_h
            if cfg.mode == "dual" and w is not None and t >= cfg.t0_s - cfg.init_window_s:
                self.init_samples[i].append((w[0], w[1]))
            if cfg.mode == "dual" and t >= cfg.t0_s - 1e-9 and w is not None:
                X_WH_w = self.at(w[2], t, X_WH[i], i)  # the hand where the wrench was
                if self.inits[i] is None and not self.init_failed:
                    samples = self.init_samples[i]
                    f0 = np.mean([s[0] for s in samples], axis=0)
                    tau0 = float(np.mean([s[1] for s in samples]))
                    try:
                        self.inits[i] = init_haptic_track(
                            f0,
                            tau0,
                            self.at(w[2], t, X_truth, 2),
                            X_WH_w,
                            self.r0,
                            Sigma_W0=self.sigma_W[i] / len(samples),
                            min_force_n=cfg.contact_force_n,
                        )
                    except (ConfigError, SensorError) as exc:
                        self.init_failed = f"{key}: {exc}"
                init = self.inits[i]
                if init is not None:
                    est = estimate_object_pose(
                        init,
                        X_WH_w,
                        w[0],
                        w[1],
                        self.r0,
                        self.sigma_W[i],
                        cov_floor=self.floor,
                        slip_std_m=cfg.slip_std_m,
                        normal_std_m=cfg.normal_std_m,
                        min_force_n=cfg.contact_force_n,
                    )
                    estimates.append(est)
                    row[f"{key}_valid"] = est.valid
                    row[f"{key}_est"] = est.pose
                    row[f"{key}_cov"] = est.cov
                    row[f"{key}_est_t"] = w[2]
        if len(estimates) == 2:
            try:
                fused = fuse_hand_estimates(estimates, joint=self.config.joint_fusion)
            except ConfigError:  # both hands exact along one direction (no floor): no fusion
                fused = HandPoseEstimate(False, np.zeros(3), np.zeros((3, 3)))
            self.walls.append(time.perf_counter() - t_wall)
            row["fused_valid"] = fused.valid
            row["fused_est"] = fused.pose
            row["fused_cov"] = fused.cov
            # both wrenches are sampled at the same physics step (same rate and delay)
            row["fused_est_t"] = row[f"{HAND_KEYS[0]}_est_t"]
        self.prev = (t, X_WH[0], X_WH[1], X_truth)
        self.recorder.record(row)


def run_trial(
    config: HapticConfig, *, progress: Callable[[float], None] | None = None
) -> HapticOutcome:
    """Run one trial; a failure becomes ``status="failed"`` with a reason, never an exception
    (an unexpected one is kept in ``HapticOutcome.error`` for the caller to re-raise)."""
    wall0 = time.perf_counter()
    world = build_world(config, np.random.default_rng(np.random.SeedSequence(config.seed)))
    plant = world.plant
    task = build_task(config)
    first = task.at(0.0)
    from inhand.control.dual_arm_rolling import pair_targets
    from inhand.kinematics.planar_arm import planar_arm_ik

    p1, p2, _ = pair_targets(first, first.separation_m)
    plant.set_joint_positions(
        np.concatenate([planar_arm_ik(world.arms[i], p).q for i, p in enumerate((p1, p2))])
    )
    controller = DualArmRolling(
        DualArmRollingConfig(kp_nm_per_rad=config.robot.kp_nm_per_rad), world.arms
    )
    n = len(world.arms) * 2
    safety = SafetyFilter(
        SafetyConfig(q_lower=np.full(n, -2 * math.pi), q_upper=np.full(n, 2 * math.pi)),
        plant.read().q_command,
    )
    tracker = _Tracker(config, world)
    controller.reset(plant.read(), task)
    failure, error = "", None
    try:
        r = run_phase(
            plant,
            controller,
            safety,
            control_dt=config.control_dt,
            duration_s=config.duration_s + 2 * config.control_dt,
            on_tick=tracker,
            progress=progress,
        )
        if r.failure:
            failure = f"simulation failed: {r.failure}"
        elif r.status.code.value not in ("done", "ok"):
            failure = f"controller: {r.status.code.value}: {r.status.reason}"
        if tracker.init_failed:
            failure = failure or f"tracking could not start at t0: {tracker.init_failed}"
    except Exception as exc:  # keep the rows; the caller re-raises after writing
        error = exc
        failure = f"internal error: {type(exc).__name__}: {exc}"
    metrics = compute_metrics(config, tracker.recorder)
    metrics["wall_time_s"] = time.perf_counter() - wall0
    metrics["sim_time_s"] = plant.time
    if not failure:
        failure = _criteria_failure(config, metrics)
    result = ExperimentResult(
        experiment=config.experiment,
        status="failed" if failure else "ok",
        failure_reason=failure,
        seed=config.seed,
        config=config,
        object={**world.obj.describe(), "initial_pose_W": list(config.object_pose_W)},
        metrics=metrics,
    )
    return HapticOutcome(result, tracker.recorder, world, config, tracker.walls, error)


def _windows(config: HapticConfig, t: np.ndarray) -> dict[str, np.ndarray]:
    """Sample masks: before the slip (all, when none) and after it."""
    if config.slip_at_s is None:
        return {"": np.ones_like(t, dtype=bool)}
    return {"": t < config.slip_at_s, "_after_slip": t >= config.slip_at_s}


def compute_metrics(config: HapticConfig, rec: Recorder) -> dict[str, object]:
    """The experiment's metrics from the recorded rows (see :mod:`.metrics`)."""
    if len(rec) == 0:
        return {}
    t = rec.column("t")
    truth = rec.column("truth_pose")
    out: dict[str, object] = {}
    if config.mode == "rolling":
        key = HAND_KEYS[0]
        th = rec.column(f"{key}_theta_haptic")
        contact = (rec.column(f"{key}_contact_truth") > 0) & np.isfinite(th)
        # Truth at the state time each wrench describes (module docstring)
        ref = truth[:, 2].copy()
        if f"{key}_wrench_t" in rec:
            w_t = rec.column(f"{key}_wrench_t")
            ok = np.isfinite(w_t)
            ref[ok] = interpolate_poses(rec.column("truth_t"), truth, w_t[ok])[:, 2]
        for suffix, win in _windows(config, t).items():
            m = orientation_metrics(th[contact & win], ref[contact & win])
            out.update({f"{k}{suffix}": v for k, v in m.items()})
        rel = np.degrees(np.asarray(wrap_angle(truth[:, 2] - rec.column(f"{key}_pose")[:, 2])))
        rel = rel[contact]
        out["rolled_range_deg"] = float(np.ptp(rel)) if rel.size else 0.0
        out["contact_time_s"] = float(contact.sum() * config.control_dt)
        return out
    tracking = t >= config.t0_s - 1e-9
    truth_t = rec.column("truth_t")
    for key in (*HAND_KEYS, "fused"):
        if f"{key}_est" not in rec:
            continue
        est, cov = rec.column(f"{key}_est"), rec.column(f"{key}_cov")
        valid = (rec.column(f"{key}_valid") > 0) & np.all(np.isfinite(est), axis=1)
        est_t = rec.column(f"{key}_est_t")
        # Truth at the state time each estimate describes (module docstring)
        ref = truth.copy()
        ok = np.isfinite(est_t)
        ref[ok] = interpolate_poses(truth_t, truth, est_t[ok])
        hand: dict[str, object] = {}
        for suffix, win in _windows(config, t).items():
            w = tracking & win
            m = tracking_metrics(est[w], cov[w], valid[w], ref[w])
            hand.update({f"{k}{suffix}": v for k, v in m.items()})
        out[key] = hand
    if tracking.any():
        p = truth[tracking]
        out["object_motion"] = {
            "x_range_mm": float(np.ptp(p[:, 0]) * 1e3),
            "y_range_mm": float(np.ptp(p[:, 1]) * 1e3),
            "theta_range_deg": float(np.degrees(np.ptp(p[:, 2]))),
        }
    slip = np.column_stack([rec.column(f"{k}_slip_speed_m_s") for k in HAND_KEYS])
    out["max_slip_speed_mm_s"] = float(np.max(slip[tracking]) * 1e3) if tracking.any() else 0.0
    return out


#: Angle from the object's x axis to the contact normal direction, per hand (hand 1 touches the
#: side at -x, so its rim contact faces +x of the object; hand 2 the side at +x).
_CONTACT_NORMAL_OFFSET_RAD = (0.0, math.pi)


def contact_model_residuals(config: HapticConfig, rec: Recorder) -> dict[str, float]:
    """The contact model error of a recorded ``dual`` trial, measured against Truth.

    Per hand, Algorithm 1 is run on the **true** contact angles (from Truth: the rim point
    facing the object side, ``theta_3 + offset - theta_H``), with the same hand poses and
    initial pose as the tracker, so the wrench noise is absent and what is left is the rolling
    model's error (creep, penetration, encoder quantisation). Its position part is split along
    the contact tangent (the object side) and normal. The orientation of that run is exact by
    construction, so the orientation's model error is measured as the excess of the tracker's
    orientation error over its predicted variance without the angle floor.

    Returns:
        ``{hand}_tangent_rms_m``, ``{hand}_normal_rms_m``, ``{hand}_orientation_excess_std_deg``
        (0 when the predicted variance is the larger) and its signed variance
        ``{hand}_orientation_excess_var_rad2`` (for pooling over trials) for each hand, and the
        pooled
        ``tangent_rms_m``, ``normal_rms_m``, ``orientation_excess_std_deg`` (root mean square
        over both hands).

    Raises:
        ConfigError: the trial is not ``dual`` or never tracked.
    """
    if config.mode != "dual" or f"{HAND_KEYS[0]}_est" not in rec:
        raise ConfigError(f"need a recorded dual trial that tracked, got mode {config.mode!r}")
    t = rec.column("t")
    truth, truth_t = rec.column("truth_pose"), rec.column("truth_t")
    floor_var = math.radians(config.floor_angle_std_deg) ** 2
    out: dict[str, float] = {}
    pooled: dict[str, list[float]] = {"tangent": [], "normal": [], "orientation": []}
    for i, key in enumerate(HAND_KEYS):
        est_t = rec.column(f"{key}_est_t")
        rows = np.flatnonzero(np.isfinite(est_t) & (rec.column(f"{key}_valid") > 0))
        te = est_t[rows]
        X_T = interpolate_poses(truth_t, truth, te)
        X_H = interpolate_poses(t, rec.column(f"{key}_pose"), te)
        a = np.asarray(wrap_angle(X_T[:, 2] + _CONTACT_NORMAL_OFFSET_RAD[i] - X_H[:, 2]))
        init = HapticTrackInit(alpha_h0_rad=float(a[0]), X_W3_0=X_T[0], X_WH_0=X_H[0])
        r0 = config.robot.hand_radius_m
        tang, norm = [], []
        for k in range(len(te)):
            push = -np.array([math.cos(a[k]), math.sin(a[k])])  # pure normal force: alpha* = a
            pose = track_object_pose(init, X_H[k], push, 0.0, r0)
            e = pose[:2] - X_T[k, :2]
            th = X_T[k, 2]
            norm.append(math.cos(th) * e[0] + math.sin(th) * e[1])
            tang.append(-math.sin(th) * e[0] + math.cos(th) * e[1])
        est, cov = rec.column(f"{key}_est")[rows], rec.column(f"{key}_cov")[rows]
        e_th = np.asarray(wrap_angle(est[:, 2] - X_T[:, 2]))
        excess = float(np.mean(e_th**2) - np.mean(cov[:, 2, 2] - floor_var))
        values = {
            "tangent": float(np.sqrt(np.mean(np.square(tang)))),
            "normal": float(np.sqrt(np.mean(np.square(norm)))),
            "orientation": math.degrees(math.sqrt(max(excess, 0.0))),
        }
        out[f"{key}_tangent_rms_m"] = values["tangent"]
        out[f"{key}_normal_rms_m"] = values["normal"]
        out[f"{key}_orientation_excess_std_deg"] = values["orientation"]
        out[f"{key}_orientation_excess_var_rad2"] = excess
        for name, v in values.items():
            pooled[name].append(v)
    out["tangent_rms_m"] = float(np.sqrt(np.mean(np.square(pooled["tangent"]))))
    out["normal_rms_m"] = float(np.sqrt(np.mean(np.square(pooled["normal"]))))
    out["orientation_excess_std_deg"] = float(np.sqrt(np.mean(np.square(pooled["orientation"]))))
    return out


def _criteria_failure(config: HapticConfig, m: dict[str, object]) -> str:
    """Why the issue's done criteria were missed ("" when met), judged before any slip."""
    if config.mode == "rolling":
        v = m.get("orientation_rms_error_deg")
        if not isinstance(v, float) or not v <= ROLLING_CRITERION_DEG:
            return f"goal missed: orientation RMS {v} deg > {ROLLING_CRITERION_DEG} deg"
        return ""
    fused = m.get("fused")
    if not isinstance(fused, dict):
        return "goal missed: no fused estimate"
    missed = []
    for k, limit in DUAL_CRITERIA.items():
        v = fused.get(k, float("nan"))
        bad = not (v >= limit) if k.startswith("nees") else not (v <= limit)
        if bad:
            missed.append(f"fused {k} {v:.3g} (limit {limit:g})")
    return "goal missed: " + ", ".join(missed) if missed else ""


def write_outputs(outcome: HapticOutcome, out_dir: Path) -> list[str]:
    """Write results.json, the recorded rows (.npz) and the plots into ``out_dir``."""
    from inhand.viz.haptic import plot_dual_errors, plot_dual_tracking, plot_rolling_orientation

    rec, cfg = outcome.recorder, outcome.config
    artifacts: list[str] = []
    if len(rec):
        rec.save_npz(out_dir / "trajectory.npz")
        artifacts.append("trajectory.npz")
        t = rec.column("t")
        truth = rec.column("truth_pose")
        if cfg.mode == "rolling":
            key = HAND_KEYS[0]
            plot_rolling_orientation(
                t,
                truth[:, 2],
                rec.column(f"{key}_theta_haptic"),
                rec.column(f"{key}_contact_truth") > 0,
                out_dir / "orientation.png",
                slip_at_s=cfg.slip_at_s,
            )
            artifacts.append("orientation.png")
        else:
            series, errors = {}, {}
            truth_t = rec.column("truth_t")
            for key in (*HAND_KEYS, "fused"):
                if f"{key}_est" in rec:
                    est = rec.column(f"{key}_est")
                    valid = rec.column(f"{key}_valid") > 0
                    est[~valid] = np.nan
                    std = np.sqrt(
                        np.maximum(np.diagonal(rec.column(f"{key}_cov"), axis1=1, axis2=2), 0)
                    )
                    series[key] = (est, std)
                    est_t = rec.column(f"{key}_est_t")
                    ref = np.full_like(est, np.nan)
                    ok = np.isfinite(est_t) & valid
                    ref[ok] = interpolate_poses(truth_t, truth, est_t[ok])
                    err = est - ref
                    err[:, 2] = wrap_angle(err[:, 2])
                    errors[key] = (err, std)
            plot_dual_errors(
                t, errors, out_dir / "pose_errors.png", t0_s=cfg.t0_s, slip_at_s=cfg.slip_at_s
            )
            artifacts.append("pose_errors.png")
            plot_dual_tracking(
                t,
                truth,
                series,
                out_dir / "pose_tracking.png",
                t0_s=cfg.t0_s,
                slip_at_s=cfg.slip_at_s,
            )
            artifacts.append("pose_tracking.png")
    outcome.result.artifacts.extend(artifacts)
    outcome.result.write(out_dir)
    return artifacts
