"""The ft-calibration experiment end to end, short: rig physics, recovery, outputs, CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from inhand.cli.main import main
from inhand.errors import ConfigError, ModelError
from inhand.experiments.haptic.ft_calibration import (
    FTCalibrationExperiment,
    FTCalibrationExperimentConfig,
    FTCalibrationOutcome,
    run_calibration,
)
from inhand.experiments.skeleton import Outcome
from inhand.models.rigs.ft_calibration_rig import (
    FLANGE_BODY,
    IMU_SENSOR,
    SENSOR_SITE,
    FTCalibrationRigConfig,
    build_ft_calibration_rig,
)
from inhand.sensors.wrist_ft import WristFTConfig, WristFTSensor
from inhand.sim.static_poses import hold_static_poses

SHORT = FTCalibrationExperimentConfig(hand=2, poses=10, validation_poses=3, hold_s=0.03)
METRICS = (
    "gain_error_pct_max",
    "force_bias_error_n_max",
    "torque_bias_error_nm_max",
    "force_residual_rms_before_n",
    "force_residual_rms_after_n",
    "torque_residual_rms_before_nm",
    "torque_residual_rms_after_nm",
)


@pytest.fixture(scope="module")
def outcome() -> FTCalibrationOutcome:
    return run_calibration(SHORT)


def test_the_static_rig_reads_the_weight_of_its_mass_and_the_imu_reads_minus_gravity() -> None:
    rig = FTCalibrationRigConfig()
    model = build_ft_calibration_rig(rig).compile()
    assert model.nv == 0 and model.body(SENSOR_SITE.replace("sensor", "load")).mass[0] == 0.5
    data = mujoco.MjData(model)
    sensor = WristFTSensor(
        WristFTConfig(name="ft", site=SENSOR_SITE, covariance=np.zeros((6, 6))), model
    )
    quats = Rotation.from_euler("xyz", [[0, 0, 0], [1.0, 0.3, -2.0]]).as_quat(scalar_first=True)
    samples = hold_static_poses(
        model,
        data,
        mocap_body=FLANGE_BODY,
        quats_WF=quats,
        sensor=sensor,
        rng=np.random.default_rng(0),
        hold_s=0.005,
        settle_s=0.002,
        mj_sensors=(IMU_SENSOR,),
    )
    R_S_imu = Rotation.from_quat(rig.quat_S_imu, scalar_first=True).as_matrix()
    for pose, quat in zip(samples, quats, strict=True):
        assert len(pose.t) == 5 and np.all(np.diff(pose.t) > 0)
        R_WS = Rotation.from_quat(quat, scalar_first=True).as_matrix()  # S is the flange's axes
        f_S = R_WS.T @ np.array([0.0, 0.0, -rig.mass_kg * 9.81])
        np.testing.assert_allclose(pose.wrench_S[:, :3], np.tile(f_S, (5, 1)), atol=1e-3)
        tau_S = np.cross(rig.p_S_com, f_S)
        np.testing.assert_allclose(pose.wrench_S[:, 3:], np.tile(tau_S, (5, 1)), atol=5e-5)
        a_S = R_S_imu @ pose.sensordata[IMU_SENSOR].mean(axis=0)
        np.testing.assert_allclose(a_S, R_WS.T @ np.array([0.0, 0.0, 9.81]), atol=1e-9)


def test_the_rig_and_the_pose_helper_reject_bad_input() -> None:
    with pytest.raises(ConfigError, match="along the sensor's z axis"):
        FTCalibrationRigConfig(p_S_com=(0.0, 0.0, 0.05))
    with pytest.raises(ConfigError, match="mass_kg"):
        FTCalibrationRigConfig(mass_kg=0.0)
    model = build_ft_calibration_rig().compile()
    data = mujoco.MjData(model)
    sensor = WristFTSensor(WristFTConfig(name="ft", site=SENSOR_SITE), model)
    kw = dict(sensor=sensor, rng=np.random.default_rng(0), hold_s=0.01, settle_s=0.01)
    with pytest.raises(ModelError, match="not a mocap body"):
        hold_static_poses(model, data, mocap_body="ft_rig_load", quats_WF=[[1, 0, 0, 0]], **kw)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="settle_s"):
        kw["settle_s"] = 0.0
        hold_static_poses(model, data, mocap_body=FLANGE_BODY, quats_WF=[[1, 0, 0, 0]], **kw)  # type: ignore[arg-type]


def test_a_short_run_recovers_the_injected_errors_within_the_done_criterion(
    outcome: FTCalibrationOutcome,
) -> None:
    assert outcome.failure_reason == ""
    m = outcome.metrics
    for key in METRICS:
        assert isinstance(m[key], float) and math.isfinite(m[key]), key
    assert m["gain_error_pct_max"] < 1.0
    assert m["force_bias_error_n_max"] < 0.01
    assert m["torque_bias_error_nm_max"] < 0.0005
    assert m["samples_per_pose"] == 30
    # before: 10 % gains on ~5 N and biases up to 0.5 N; after: the averaged noise floor
    assert m["force_residual_rms_before_n"] > 0.05
    assert m["force_residual_rms_after_n"] < m["force_residual_rms_before_n"] / 20
    assert m["torque_residual_rms_after_nm"] < m["torque_residual_rms_before_nm"] / 20
    inj = outcome.injected
    assert np.all(np.abs(np.r_[inj.c, inj.g] - 1.0) <= 0.1)
    assert np.all(np.abs(inj.f0) <= 0.5) and np.all(np.abs(inj.tau0) <= 0.01)
    assert not np.allclose(inj.c, 1.0, atol=1e-3)  # errors really were injected
    assert outcome.raw.shape == outcome.expected.shape == (13, 6) and outcome.n_fit == 10


def test_the_same_seed_gives_the_same_run_and_another_seed_another() -> None:
    cfg = FTCalibrationExperimentConfig(poses=8, validation_poses=1, hold_s=0.005, seed=4)
    a, b = run_calibration(cfg), run_calibration(cfg)
    np.testing.assert_array_equal(a.raw, b.raw)
    assert a.metrics["gain_error_pct_max"] == b.metrics["gain_error_pct_max"]
    other = run_calibration(FTCalibrationExperimentConfig(poses=8, validation_poses=1, seed=5))
    assert not np.allclose(other.injected.c, a.injected.c)


def test_bad_configs_name_the_value() -> None:
    with pytest.raises(ConfigError, match=r"poses must be >= 7.*got 3"):
        FTCalibrationExperimentConfig(poses=3)
    with pytest.raises(ConfigError, match=r"hand must be 1 or 2.*got 4"):
        FTCalibrationExperimentConfig(hand=4)
    with pytest.raises(ConfigError, match="force_fit"):
        FTCalibrationExperimentConfig(force_fit="circle")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"validation_poses must be an integer >= 1, got 0"):
        FTCalibrationExperimentConfig(validation_poses=0)
    with pytest.raises(ConfigError, match=r"gain_tol_pct must be finite and > 0, got 0\.0"):
        FTCalibrationExperimentConfig(gain_tol_pct=0.0)
    with pytest.raises(ConfigError, match=r"seed must be an integer >= 0, got -1"):
        FTCalibrationExperimentConfig(seed=-1)


def test_the_criteria_are_the_configured_bars_on_the_recovered_errors(
    outcome: FTCalibrationOutcome,
) -> None:
    exp, m = FTCalibrationExperiment(), outcome.metrics
    crit = {c.name: c for c in exp.criteria(SHORT, Outcome(metrics=m))}
    assert {k: (c.value, c.bar) for k, c in crit.items()} == {
        "gain_error_pct_max": (m["gain_error_pct_max"], 1.0),
        "force_bias_error_n_max": (m["force_bias_error_n_max"], 0.01),
        "torque_bias_error_nm_max": (m["torque_bias_error_nm_max"], 0.0005),
    }
    assert all(c.passed and "docs/haptic.md" in c.description for c in crit.values())
    # a bar tighter than the recovered error is missed, and a failed fit passes nothing
    tight = FTCalibrationExperimentConfig(gain_tol_pct=m["gain_error_pct_max"] / 2)
    (gain, *_) = exp.criteria(tight, Outcome(metrics=m))
    assert not gain.passed
    assert not any(c.passed for c in exp.criteria(SHORT, Outcome(metrics={})))


def test_cli_writes_results_and_plots_and_rejects_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "ftc"
    args = ["--out", str(out), "--poses", "8", "--validation-poses", "2", "--hold", "0.01"]
    assert main(["run", "ft-calibration", *args, "--hand", "2", "--seed", "1"]) == 0
    doc = json.loads((out / "results.json").read_text())
    assert doc["experiment"] == "ft-calibration" and doc["seed"] == 1
    assert doc["config"]["hand"] == 2 and doc["config"]["poses"] == 8
    assert set(doc["object"]["injected_sensor_errors"]) == {"c", "f0_n", "g", "tau0_nm"}
    # the written figures are the run's, computed again from the same seed
    again = run_calibration(
        FTCalibrationExperimentConfig(hand=2, seed=1, poses=8, validation_poses=2, hold_s=0.01)
    )
    for key in ("gain_error_pct_max", "force_bias_error_n_max", "force_residual_rms_after_n"):
        assert doc["metrics"][key] == pytest.approx(again.metrics[key], rel=1e-12)
    injected_c = doc["object"]["injected_sensor_errors"]["c"]
    np.testing.assert_allclose(injected_c, again.injected.c, rtol=1e-12)
    crit = {c["name"]: c for c in doc["criteria"]}
    assert crit["gain_error_pct_max"]["value"] == doc["metrics"]["gain_error_pct_max"]
    passed = all(c["passed"] for c in doc["criteria"])
    assert doc["status"] == ("ok" if passed else "failed")
    assert doc["artifacts"] == ["ft_calibration_scatter.png", "ft_calibration_residuals.png"]
    for name in doc["artifacts"]:
        assert (out / name).stat().st_size > 10_000
    capsys.readouterr()
    assert main(["run", "ft-calibration", "--out", str(out), "--poses", "4"]) == 2
    assert "poses must be >= 7" in capsys.readouterr().err
    assert main(["run", "ft-calibration", "--out", str(out), "--hand", "3"]) == 2
    assert "hand must be 1 or 2 (s5 Eqs. A7, A8), got 3" in capsys.readouterr().err
