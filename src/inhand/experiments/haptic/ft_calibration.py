"""The ``ft-calibration`` experiment: s5 Appendix A.1 (Fig. A1) on a simulated rig.

A wrist F/T sensor with injected gain and bias errors (drawn from the seed) carries a known mass
at a known centre of mass. The rig is held at N random static orientations; at each, the sensor
is averaged over ``hold_s`` of 1 kHz samples and an ideal IMU gives gravity in S, hence the
expected force ``f~ = m g_S`` and torque ``tau~ = r_COM x f~``. The gains and biases are then
regressed (Eqs. A1-A5) and compared with the injected ones; the residual wrench before and
after calibration (Eqs. A3, A6) is measured on further validation poses not used in the fit.

The regression sees only what a real calibration has: averaged sensor readings, the IMU's
gravity vector, the scale-measured mass and the COM offset of the rig's drawing.

Criteria (docs/haptic.md): every recovered gain within 1 %, every force bias within 0.01 N and
every torque bias within 0.0005 N m of the injected ones.

``inhand run ft-calibration [--out DIR] [--seed N] [--poses N] [--hand 1|2] ...``
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from inhand.errors import ConfigError
from inhand.estimation.ft_calibration import (
    MIN_FORCE_POSES,
    FTCalibration,
)
from inhand.experiments.criteria import Criterion, at_most
from inhand.experiments.registry import register
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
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
    WristFTConfig,
    WristFTSensor,
    paper_ft_config,
)
from inhand.sim.static_poses import StaticPoseSamples, hold_static_poses

from .ft_calibration_config import FTCalibrationExperimentConfig

__all__ = [
    "FTCalibrationExperiment",
    "FTCalibrationExperimentConfig",
    "FTCalibrationOutcome",
    "run_calibration",
    "write_plots",
]

FloatArray = NDArray[np.float64]
NAME = "ft-calibration"


@dataclass(frozen=True, eq=False)
class FTCalibrationOutcome:
    """A run's figures and its per-pose data (N fitted poses then the validation poses).

    Attributes:
        metrics: the recovered-vs-injected errors and the residuals before / after.
        failure_reason: why the procedure failed ("" when the fit ran; e.g. degenerate poses).
        object: the sensor's true errors and configuration, for the record.
        injected: the sensor's true errors.
        fitted: the recovered calibration (None when the fit failed).
        expected: [f~, tau~] per pose, (N + V, 6).
        raw: averaged raw readings per pose, (N + V, 6).
        calibrated: ``raw`` after calibration, (N + V, 6) (NaN when the fit failed).
        n_fit: how many leading rows were used in the fit.
    """

    metrics: dict[str, Any]
    failure_reason: str
    object: dict[str, Any]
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


def _injected_errors(
    config: FTCalibrationExperimentConfig, rng: np.random.Generator
) -> FTCalibration:
    """The sensor's true gain and bias errors, drawn uniformly within the configured bounds."""
    ge, fb, tb = config.gain_error_max, config.force_bias_max_n, config.torque_bias_max_nm
    return FTCalibration(
        c=rng.uniform(1 - ge, 1 + ge, 3),
        f0=rng.uniform(-fb, fb, 3),
        g=rng.uniform(1 - ge, 1 + ge, 3),
        tau0=rng.uniform(-tb, tb, 3),
    )


def _sensor_config(config: FTCalibrationExperimentConfig, injected: FTCalibration) -> WristFTConfig:
    """The paper's sensor (hand 1 or 2) with the injected errors, measuring the whole load."""
    resolution: dict[str, Any] = {}
    if config.datasheet_resolution:
        resolution = {
            "resolution_n": DATASHEET_RESOLUTION_N,
            "resolution_nm": DATASHEET_RESOLUTION_NM,
        }
    return paper_ft_config(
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


def _hold_poses(
    config: FTCalibrationExperimentConfig,
    ft_config: WristFTConfig,
    rngs: tuple[np.random.Generator, np.random.Generator],
    progress: Callable[[int], None] | None,
) -> tuple[FloatArray, FloatArray, int]:
    """Hold the rig at random orientations (rngs: poses, noise): the averaged raw wrench and
    the IMU's expected wrench per pose, (N + V, 6) each, and the fewest samples of a pose."""
    model = build_ft_calibration_rig(config.rig).compile()
    data = mujoco.MjData(model)
    sensor = WristFTSensor(ft_config, model)
    n_total = config.poses + config.validation_poses
    quats = Rotation.random(n_total, rng=rngs[0]).as_quat(scalar_first=True)
    samples = hold_static_poses(
        model,
        data,
        mocap_body=FLANGE_BODY,
        quats_WF=quats,
        sensor=sensor,
        rng=rngs[1],
        hold_s=config.hold_s,
        settle_s=config.settle_s,
        mj_sensors=(IMU_SENSOR,),
        progress=progress,
    )
    raw = np.array([s.wrench_S.mean(axis=0) for s in samples])
    expected = np.array([_expected_wrench(s, config.rig) for s in samples])
    return raw, expected, int(min(len(s.t) for s in samples))


def _fit_metrics(
    config: FTCalibrationExperimentConfig,
    injected: FTCalibration,
    fitted: FTCalibration,
    raw: FloatArray,
    expected: FloatArray,
) -> tuple[FloatArray, dict[str, Any]]:
    """The calibrated wrenches and the recovered-vs-injected metrics."""
    n, val = config.poses, slice(config.poses, None)
    calibrated = np.hstack(
        [fitted.calibrate_force(raw[:, :3]), fitted.calibrate_torque(raw[:, 3:])]
    )
    gain_err_pct = 100.0 * np.abs(
        np.concatenate([fitted.c / injected.c, fitted.g / injected.g]) - 1.0
    )
    metrics: dict[str, Any] = {
        "gain_error_pct_max": float(gain_err_pct.max()),
        "force_bias_error_n_max": float(np.max(np.abs(fitted.f0 - injected.f0))),
        "torque_bias_error_nm_max": float(np.max(np.abs(fitted.tau0 - injected.tau0))),
        "force_residual_rms_after_n": _rms(calibrated[val, :3] - expected[val, :3]),
        "torque_residual_rms_after_nm": _rms(calibrated[val, 3:] - expected[val, 3:]),
        "force_residual_rms_after_fit_poses_n": _rms(calibrated[:n, :3] - expected[:n, :3]),
        "torque_residual_rms_after_fit_poses_nm": _rms(calibrated[:n, 3:] - expected[:n, 3:]),
        "recovered": {"c": fitted.c, "f0_n": fitted.f0, "g": fitted.g, "tau0_nm": fitted.tau0},
    }
    return calibrated, metrics


def run_calibration(
    config: FTCalibrationExperimentConfig, *, progress: Callable[[int], None] | None = None
) -> FTCalibrationOutcome:
    """Simulate the rig, regress the calibration and measure it (writes nothing); ``progress``
    is called with 1 after each pose."""
    wall0 = time.perf_counter()
    rng_errors, rng_poses, rng_noise = np.random.default_rng(config.seed).spawn(3)
    injected = _injected_errors(config, rng_errors)
    ft_config = _sensor_config(config, injected)
    raw, expected, per_pose = _hold_poses(config, ft_config, (rng_poses, rng_noise), progress)
    n, val = config.poses, slice(config.poses, None)
    metrics: dict[str, Any] = {
        "force_residual_rms_before_n": _rms(raw[val, :3] - expected[val, :3]),
        "torque_residual_rms_before_nm": _rms(raw[val, 3:] - expected[val, 3:]),
        "samples_per_pose": per_pose,
    }
    failure = ""
    try:
        fitted: FTCalibration | None = FTCalibration.fit(
            raw[:n, :3], expected[:n, :3], raw[:n, 3:], expected[:n, 3:], method=config.force_fit
        )
    except ConfigError as exc:  # e.g. a degenerate random pose set: the procedure fails
        fitted, failure = None, f"calibration fit failed: {exc}"
        calibrated = np.full_like(raw, np.nan)
    if fitted is not None:
        calibrated, fit_metrics = _fit_metrics(config, injected, fitted, raw, expected)
        metrics |= fit_metrics
    metrics["wall_time_s"] = time.perf_counter() - wall0
    errors = {"c": injected.c, "f0_n": injected.f0, "g": injected.g, "tau0_nm": injected.tau0}
    return FTCalibrationOutcome(
        metrics=metrics,
        failure_reason=failure,
        object={"injected_sensor_errors": errors, "sensor": ft_config},
        injected=injected,
        fitted=fitted,
        expected=expected,
        raw=raw,
        calibrated=calibrated,
        n_fit=n,
    )


def write_plots(
    config: FTCalibrationExperimentConfig, outcome: FTCalibrationOutcome, out_dir: Path
) -> list[str]:
    """Expected vs measured and the residuals, before and after (none when the fit failed)."""
    from inhand.viz.ft_calibration import plot_expected_vs_measured, plot_residuals

    if outcome.fitted is None:  # nothing calibrated to plot
        return []
    title = f"F/T calibration, hand {config.hand} noise, {config.poses} poses x {config.hold_s:g} s"
    names = ["ft_calibration_scatter.png", "ft_calibration_residuals.png"]
    args = (outcome.expected, outcome.raw, outcome.calibrated)
    plot_expected_vs_measured(*args, out_dir / names[0], title=title)
    plot_residuals(*args, out_dir / names[1], title=title + " (all poses)")
    return names


def _errors_table(
    outcome: FTCalibrationOutcome,
) -> list[tuple[str, Sequence[str], Sequence[Sequence[Any]]]]:
    """Injected vs recovered gains and biases, per axis (none when the fit failed)."""
    inj, fit = outcome.injected, outcome.fitted
    if fit is None:
        return []
    rows = [
        ["c", *inj.c, *fit.c],
        ["f0 [N]", *inj.f0, *fit.f0],
        ["g", *inj.g, *fit.g],
        ["tau0 [N m]", *inj.tau0, *fit.tau0],
    ]
    header = ["", "inj x", "inj y", "inj z", "fit x", "fit y", "fit z"]
    return [("", header, [[r[0], *(f"{v:.5f}" for v in r[1:])] for r in rows])]


class FTCalibrationExperiment(Experiment[FTCalibrationExperimentConfig]):
    """s5 App. A.1: a wrist F/T sensor's gains and biases regressed on a simulated rig."""

    name = NAME
    summary = "s5 App. A.1: calibrate a wrist F/T sensor's gains and biases on a rig"
    metric_descriptions: ClassVar[Mapping[str, str]] = MappingProxyType(
        {
            "force_residual_rms_before_n": "raw force against the expected m g, validation",
            "samples_per_pose": "sensor samples averaged at each pose (fewest)",
            "gain_error_pct_max": "worst recovered gain against the injected one (judged)",
            "force_bias_error_n_max": "worst recovered force bias error (judged)",
            "torque_bias_error_nm_max": "worst recovered torque bias error (judged)",
            "force_residual_rms_after_n": "calibrated force against m g, validation poses",
            "torque_residual_rms_after_nm": "calibrated torque against r x m g, validation",
            "force_residual_rms_after_fit_poses_n": "the same on the poses of the fit",
        }
    )

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--poses", type=int, default=24, help=f"static poses fitted (>= {MIN_FORCE_POSES})"
        )
        p.add_argument("--validation-poses", type=int, default=8, help="extra poses, not fitted")
        p.add_argument("--hand", type=int, default=1, help="sensor noise of hand 1 (A7) or 2 (A8)")
        p.add_argument("--hold", type=float, default=0.2, help="averaging time per pose, s")
        p.add_argument("--noise-scale", type=float, default=1.0, help="multiplies the noise std")
        p.add_argument(
            "--force-fit", default="magnitude", help="magnitude (Eq. A1, default) or vector"
        )
        p.add_argument(
            "--datasheet-resolution",
            action="store_true",
            help="quantise at Table A1's 0.02 N / 0.0005 N m (default: 1/16 of it)",
        )

    def config_from_args(self, args: argparse.Namespace) -> FTCalibrationExperimentConfig:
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

    def default_config(self) -> FTCalibrationExperimentConfig:
        return FTCalibrationExperimentConfig()

    def fast_config(self) -> FTCalibrationExperimentConfig:
        return FTCalibrationExperimentConfig(poses=10, validation_poses=3, hold_s=0.03)

    def run(self, config: FTCalibrationExperimentConfig, ctx: RunContext) -> Outcome:
        total = config.poses + config.validation_poses
        done: dict[str, Any] = {"poses_held": 0, "poses": total}
        ctx.keep(Outcome(metrics=done))  # partial: how many poses were held
        update = ctx.progress(total, "pose")

        def on_pose(n: int) -> None:
            done["poses_held"] += n
            update(n)

        result = run_calibration(config, progress=on_pose)
        return Outcome(
            metrics=result.metrics,
            failure_reason=result.failure_reason,
            object=result.object,
            data=result,
            tables=_errors_table(result),
        )

    def criteria(self, config: FTCalibrationExperimentConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        source = "docs/haptic.md (haptic issue): every recovered"
        return [
            at_most(
                "gain_error_pct_max",
                m.get("gain_error_pct_max"),
                config.gain_tol_pct,
                f"{source} gain (c, g) within {config.gain_tol_pct:g} % of the injected one",
            ),
            at_most(
                "force_bias_error_n_max",
                m.get("force_bias_error_n_max"),
                config.force_bias_tol_n,
                f"{source} force bias within {config.force_bias_tol_n:g} N",
            ),
            at_most(
                "torque_bias_error_nm_max",
                m.get("torque_bias_error_nm_max"),
                config.torque_bias_tol_nm,
                f"{source} torque bias within {config.torque_bias_tol_nm:g} N m",
            ),
        ]

    def plots(
        self, config: FTCalibrationExperimentConfig, outcome: Outcome, out_dir: Path
    ) -> list[str]:
        if not isinstance(outcome.data, FTCalibrationOutcome):
            return []
        return write_plots(config, outcome.data, out_dir)

    def headline(self, config: FTCalibrationExperimentConfig) -> str:
        return f"{NAME}: hand {config.hand}, {config.poses} poses, seed {config.seed}"


register(FTCalibrationExperiment())
