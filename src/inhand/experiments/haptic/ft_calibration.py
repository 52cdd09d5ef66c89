"""The ``ft-calibration`` experiment: s5 Appendix A.1 (Fig. A1) on a simulated rig.

A wrist F/T sensor with injected gain and bias errors (drawn from the seed) carries a known mass
at a known centre of mass. The rig is held at N random static orientations; at each, the sensor
is averaged over ``hold_s`` of 1 kHz samples and an ideal IMU gives gravity in S, hence the
expected force ``f~ = m g_S`` and torque ``tau~ = r_COM x f~``. The gains and biases are then
regressed (Eqs. A1-A5) and compared with the injected ones; the residual wrench before and
after calibration (Eqs. A3, A6) is measured on further validation poses not used in the fit.

The regression sees only what a real calibration has: averaged sensor readings, the IMU's
gravity vector, the scale-measured mass and the COM offset of the rig's drawing.

``inhand run ft-calibration [--out DIR] [--seed N] [--poses N] [--hand 1|2] ...``
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_args

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from inhand.errors import ConfigError
from inhand.estimation.ft_calibration import (
    MIN_FORCE_POSES,
    ForceFitMethod,
    FTCalibration,
)
from inhand.experiments.legacy import ExperimentEntry, register
from inhand.experiments.results import ExperimentResult
from inhand.experiments.table import format_table
from inhand.models.rigs.ft_calibration_rig import (
    FLANGE_BODY,
    IMU_SENSOR,
    SENSOR_SITE,
    FTCalibrationRigConfig,
    build_ft_calibration_rig,
)
from inhand.sensors.wrist_ft import (
    DATASHEET_RESOLUTION_N,
    DATASHEET_RESOLUTION_NM,
    WristFTSensor,
    paper_ft_config,
)
from inhand.sim.static_poses import StaticPoseSamples, hold_static_poses

__all__ = ["FTCalibrationExperimentConfig", "FTCalibrationOutcome", "run_calibration"]

FloatArray = NDArray[np.float64]
NAME = "ft-calibration"


@dataclass(frozen=True, kw_only=True)
class FTCalibrationExperimentConfig:
    """One calibration run.

    Attributes:
        seed: seed of every random draw (injected errors, poses, sensor noise; one stream each).
        hand: whose noise the sensor has: 1 (Eq. A7) or 2 (Eq. A8, ~5x noisier).
        poses: static poses used in the fit, >= MIN_FORCE_POSES.
        validation_poses: further poses, not fitted, on which the residuals are measured.
        hold_s: averaging time per pose, s (at the sensor's 1 kHz).
        settle_s: time discarded after each pose change, s.
        noise_scale: multiplies the paper's noise std.
        datasheet_resolution: quantise at Table A1's 0.02 N / 0.0005 N m instead of the
            sensor's default 1/16 of it (see WristFTConfig.resolution_n).
        gain_error_max: injected gains are drawn uniformly in [1 - x, 1 + x] (c and g).
        force_bias_max_n: injected force biases uniform in [-x, x], N.
        torque_bias_max_nm: injected torque biases uniform in [-x, x], N m.
        force_fit: "magnitude" (Eq. A1, the paper's) or "vector".
        gain_tol_pct: done criterion on every recovered gain, percent.
        force_bias_tol_n: done criterion on every force bias, N.
        torque_bias_tol_nm: done criterion on every torque bias, N m.
        rig: the calibration rig (mass, COM offset, IMU mounting).
    """

    seed: int = 0
    hand: int = 1
    poses: int = 24
    validation_poses: int = 8
    hold_s: float = 0.2
    settle_s: float = 0.01
    noise_scale: float = 1.0
    datasheet_resolution: bool = False
    gain_error_max: float = 0.1
    force_bias_max_n: float = 0.5
    torque_bias_max_nm: float = 0.01
    force_fit: ForceFitMethod = "magnitude"
    gain_tol_pct: float = 1.0
    force_bias_tol_n: float = 0.01
    torque_bias_tol_nm: float = 0.0005
    rig: FTCalibrationRigConfig = field(default_factory=FTCalibrationRigConfig)

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.hand not in (1, 2):
            raise ConfigError(f"hand must be 1 or 2 (s5 Eqs. A7, A8), got {self.hand!r}")
        if self.poses < MIN_FORCE_POSES:
            raise ConfigError(
                f"poses must be >= {MIN_FORCE_POSES} (6 unknowns of Eq. A1 plus one), "
                f"got {self.poses}"
            )
        if self.validation_poses < 1:
            raise ConfigError(f"validation_poses must be >= 1, got {self.validation_poses}")
        if not (np.isfinite(self.hold_s) and 0.0 < self.hold_s <= 10.0):
            raise ConfigError(f"hold_s must be in (0, 10] s, got {self.hold_s}")
        if not (np.isfinite(self.settle_s) and 0.001 <= self.settle_s <= 1.0):
            raise ConfigError(
                f"settle_s must be in [0.001, 1] s (>= the delay), got {self.settle_s}"
            )
        if not (np.isfinite(self.noise_scale) and self.noise_scale >= 0.0):
            raise ConfigError(f"noise_scale must be >= 0, got {self.noise_scale}")
        if not (0.0 <= self.gain_error_max < 0.5):
            raise ConfigError(f"gain_error_max must be in [0, 0.5), got {self.gain_error_max}")
        for name in ("force_bias_max_n", "torque_bias_max_nm"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0.0):
                raise ConfigError(f"{name} must be finite and >= 0, got {v}")
        if self.force_fit not in get_args(ForceFitMethod):
            raise ConfigError(f"force_fit must be 'magnitude' or 'vector', got {self.force_fit!r}")


@dataclass(frozen=True, eq=False)
class FTCalibrationOutcome:
    """A run's result and its per-pose data (N fitted poses then the validation poses).

    Attributes:
        result: what results.json holds.
        injected: the sensor's true errors.
        fitted: the recovered calibration (None when the fit failed, e.g. degenerate poses).
        expected: [f~, tau~] per pose, (N + V, 6).
        raw: averaged raw readings per pose, (N + V, 6).
        calibrated: ``raw`` after calibration, (N + V, 6) (NaN when the fit failed).
        n_fit: how many leading rows were used in the fit.
    """

    result: ExperimentResult
    injected: FTCalibration
    fitted: FTCalibration | None
    expected: FloatArray
    raw: FloatArray
    calibrated: FloatArray
    n_fit: int


def _expected_wrench(samples: StaticPoseSamples, rig: FTCalibrationRigConfig) -> FloatArray:
    """[f~, tau~] (6,) from the IMU: g_S = -R_S_IMU a_IMU (static), f~ = m g_S, tau~ = r x f~."""
    a_imu = samples.sensordata[IMU_SENSOR].mean(axis=0)
    R_S_imu = Rotation.from_quat(rig.quat_S_imu, scalar_first=True).as_matrix()
    f_exp = rig.mass_kg * -(R_S_imu @ a_imu)
    return np.concatenate([f_exp, np.cross(np.asarray(rig.p_S_com), f_exp)])


def _rms(x: FloatArray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def run_calibration(
    config: FTCalibrationExperimentConfig, *, show_progress: bool = False
) -> FTCalibrationOutcome:
    """Simulate the rig, regress the calibration and measure it (writes nothing)."""
    wall0 = time.perf_counter()
    rng_errors, rng_poses, rng_noise = np.random.default_rng(config.seed).spawn(3)
    ge, fb, tb = config.gain_error_max, config.force_bias_max_n, config.torque_bias_max_nm
    injected = FTCalibration(
        c=rng_errors.uniform(1 - ge, 1 + ge, 3),
        f0=rng_errors.uniform(-fb, fb, 3),
        g=rng_errors.uniform(1 - ge, 1 + ge, 3),
        tau0=rng_errors.uniform(-tb, tb, 3),
    )
    resolution: dict[str, Any] = {}
    if config.datasheet_resolution:
        resolution = {
            "resolution_n": DATASHEET_RESOLUTION_N,
            "resolution_nm": DATASHEET_RESOLUTION_NM,
        }
    ft_config = paper_ft_config(
        config.hand,
        name="ft",
        site=SENSOR_SITE,
        noise_scale=config.noise_scale,
        force_gain=tuple(injected.c),
        force_bias_n=tuple(injected.f0),
        torque_gain=tuple(injected.g),
        torque_bias_nm=tuple(injected.tau0),
        compensate_inertia=False,  # the calibration mass is the load: measure all of it
        **resolution,
    )
    model = build_ft_calibration_rig(config.rig).compile()
    data = mujoco.MjData(model)
    sensor = WristFTSensor(ft_config, model)
    n_total = config.poses + config.validation_poses
    quats = Rotation.random(n_total, rng=rng_poses).as_quat(scalar_first=True)
    bar = tqdm(total=n_total, unit="pose", disable=not show_progress, leave=False)
    try:
        samples = hold_static_poses(
            model,
            data,
            mocap_body=FLANGE_BODY,
            quats_WF=quats,
            sensor=sensor,
            rng=rng_noise,
            hold_s=config.hold_s,
            settle_s=config.settle_s,
            mj_sensors=(IMU_SENSOR,),
            progress=bar.update,
        )
    finally:
        bar.close()
    raw = np.array([s.wrench_S.mean(axis=0) for s in samples])
    expected = np.array([_expected_wrench(s, config.rig) for s in samples])
    n = config.poses
    try:
        fitted: FTCalibration | None = FTCalibration.fit(
            raw[:n, :3], expected[:n, :3], raw[:n, 3:], expected[:n, 3:], method=config.force_fit
        )
    except ConfigError as exc:  # e.g. a degenerate random pose set: the trial fails
        fitted, fit_error = None, str(exc)
    val = slice(n, None)
    metrics: dict[str, Any] = {
        "force_residual_rms_before_n": _rms(raw[val, :3] - expected[val, :3]),
        "torque_residual_rms_before_nm": _rms(raw[val, 3:] - expected[val, 3:]),
        "samples_per_pose": int(min(len(s.t) for s in samples)),
    }
    if fitted is None:
        calibrated = np.full_like(raw, np.nan)
        misses = [f"calibration fit failed: {fit_error}"]
    else:
        calibrated = np.hstack(
            [fitted.calibrate_force(raw[:, :3]), fitted.calibrate_torque(raw[:, 3:])]
        )
        gain_err_pct = 100.0 * np.abs(
            np.concatenate([fitted.c / injected.c, fitted.g / injected.g]) - 1.0
        )
        metrics |= {
            "gain_error_pct_max": float(gain_err_pct.max()),
            "force_bias_error_n_max": float(np.max(np.abs(fitted.f0 - injected.f0))),
            "torque_bias_error_nm_max": float(np.max(np.abs(fitted.tau0 - injected.tau0))),
            "force_residual_rms_after_n": _rms(calibrated[val, :3] - expected[val, :3]),
            "torque_residual_rms_after_nm": _rms(calibrated[val, 3:] - expected[val, 3:]),
            "force_residual_rms_after_fit_poses_n": _rms(calibrated[:n, :3] - expected[:n, :3]),
            "torque_residual_rms_after_fit_poses_nm": _rms(calibrated[:n, 3:] - expected[:n, 3:]),
            "recovered": {"c": fitted.c, "f0_n": fitted.f0, "g": fitted.g, "tau0_nm": fitted.tau0},
        }
        misses = [
            f"{label} {metrics[key]:.3g} > {tol:g}"
            for key, tol, label in (
                ("gain_error_pct_max", config.gain_tol_pct, "gain error %"),
                ("force_bias_error_n_max", config.force_bias_tol_n, "force bias error N"),
                ("torque_bias_error_nm_max", config.torque_bias_tol_nm, "torque bias error N m"),
            )
            if metrics[key] > tol
        ]
    metrics["wall_time_s"] = time.perf_counter() - wall0
    result = ExperimentResult(
        experiment=NAME,
        status="failed" if misses else "ok",
        failure_reason="; ".join(misses),
        seed=config.seed,
        config=config,
        object={
            "injected_sensor_errors": {
                "c": injected.c,
                "f0_n": injected.f0,
                "g": injected.g,
                "tau0_nm": injected.tau0,
            },
            "sensor": ft_config,
        },
        metrics=metrics,
    )
    return FTCalibrationOutcome(
        result=result,
        injected=injected,
        fitted=fitted,
        expected=expected,
        raw=raw,
        calibrated=calibrated,
        n_fit=n,
    )


def write_outputs(outcome: FTCalibrationOutcome, out_dir: Path) -> list[str]:
    """Write the plots and results.json into ``out_dir``; returns the artifact names."""
    from inhand.viz.ft_calibration import plot_expected_vs_measured, plot_residuals

    cfg = outcome.result.config
    title = f"F/T calibration, hand {cfg.hand} noise, {cfg.poses} poses x {cfg.hold_s:g} s"
    names = ["ft_calibration_scatter.png", "ft_calibration_residuals.png"]
    if outcome.fitted is None:  # nothing calibrated to plot
        names = []
    else:
        args = (outcome.expected, outcome.raw, outcome.calibrated)
        plot_expected_vs_measured(*args, out_dir / names[0], title=title)
        plot_residuals(*args, out_dir / names[1], title=title + " (all poses)")
    outcome.result.artifacts[:] = names
    outcome.result.write(out_dir)
    return names


def _run_cli(
    config: FTCalibrationExperimentConfig, out_dir: Path, show_progress: bool
) -> ExperimentResult:
    outcome = run_calibration(config, show_progress=show_progress)
    names = write_outputs(outcome, out_dir)
    m = outcome.result.metrics
    print(f"{NAME}: hand {config.hand}, {config.poses} poses, seed {config.seed}")
    keys = [k for k, v in m.items() if isinstance(v, float)]
    print(format_table(["metric", "value"], [[k, m[k]] for k in keys]))
    inj, fit = outcome.injected, outcome.fitted
    if fit is not None:
        rows = [
            ["c", *inj.c, *fit.c],
            ["f0 [N]", *inj.f0, *fit.f0],
            ["g", *inj.g, *fit.g],
            ["tau0 [N m]", *inj.tau0, *fit.tau0],
        ]
        header = ["", "inj x", "inj y", "inj z", "fit x", "fit y", "fit z"]
        print(format_table(header, [[r[0], *(f"{v:.5f}" for v in r[1:])] for r in rows]))
    reason = outcome.result.failure_reason
    print(f"status: {outcome.result.status}" + (f" ({reason})" if reason else ""))
    print(f"wrote {', '.join(str(out_dir / n) for n in ['results.json', *names])}")
    return outcome.result


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=0, help="seed of errors, poses and noise")
    p.add_argument("--out", default="out/ft-calibration", help="output folder")
    p.add_argument(
        "--poses", type=int, default=24, help=f"static poses fitted (>= {MIN_FORCE_POSES})"
    )
    p.add_argument("--validation-poses", type=int, default=8, help="extra poses, not fitted")
    p.add_argument("--hand", type=int, default=1, help="sensor noise of hand 1 (A7) or 2 (A8)")
    p.add_argument("--hold", type=float, default=0.2, help="averaging time per pose, s")
    p.add_argument("--noise-scale", type=float, default=1.0, help="multiplies the noise std")
    p.add_argument("--force-fit", default="magnitude", help="magnitude (Eq. A1, default) or vector")
    p.add_argument(
        "--datasheet-resolution",
        action="store_true",
        help="quantise at Table A1's 0.02 N / 0.0005 N m (default: 1/16 of it)",
    )


def _from_args(args: argparse.Namespace) -> FTCalibrationExperimentConfig:
    return FTCalibrationExperimentConfig(
        seed=args.seed,
        hand=args.hand,
        poses=args.poses,
        validation_poses=args.validation_poses,
        hold_s=args.hold,
        noise_scale=args.noise_scale,
        force_fit=args.force_fit,
        datasheet_resolution=args.datasheet_resolution,
    )


register(
    ExperimentEntry(
        name=NAME,
        summary="s5 App. A.1: calibrate a wrist F/T sensor's gains and biases on a rig",
        add_arguments=_add_arguments,
        from_args=_from_args,
        run=_run_cli,
        default_config=FTCalibrationExperimentConfig,
    )
)
