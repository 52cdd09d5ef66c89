"""The s5 haptic experiments, smoke-run short: tracking accuracy, slip reporting, CLI inputs."""

import argparse
import dataclasses
import json
import re

import numpy as np
import pytest

from inhand.cli.main import main
from inhand.errors import ConfigError
from inhand.estimation.haptic_floats import pose_between
from inhand.experiments.haptic.bench import HapticBenchConfig, bench_haptic
from inhand.experiments.haptic.config import (
    DisturbanceConfig,
    EstimatorConfig,
    HapticConfig,
    MotionConfig,
    SceneConfig,
    SensorsConfig,
)
from inhand.experiments.haptic.experiment import HapticDualExperiment
from inhand.experiments.haptic.hold import HoldCheck, HoldWatch
from inhand.experiments.haptic.metrics import interpolate_poses
from inhand.experiments.haptic.outputs import write_outputs
from inhand.experiments.haptic.residuals import contact_model_residuals
from inhand.experiments.haptic.run import run_trial, tracker_config
from inhand.experiments.haptic.scoring import trial_criteria
from inhand.experiments.haptic.task import build_task
from inhand.experiments.haptic.world import HAND_KEYS
from inhand.experiments.skeleton import run_experiment
from inhand.models.arms.planar_dual_arm import FT_FORCE_SENSORS, FT_TORQUE_SENSORS
from inhand.sensors.wrist_ft import WristFTSensor

SHORT = MotionConfig(close_s=0.4, settle_s=0.3, leg_s=0.3, roll_s=0.4)


@pytest.fixture(scope="module")
def dual_outcome():
    return run_trial(HapticConfig(mode="dual", seed=3, motion=SHORT))


def test_dual_tracks_the_object_within_the_paper_figures(dual_outcome, tmp_path):
    m = dual_outcome.metrics
    assert dual_outcome.failure_reason == "" and dual_outcome.error is None
    assert m["object_motion"]["theta_range_deg"] > 10  # the object really rolled
    fused, h1, h2 = m["fused"], m["hand1"], m["hand2"]
    assert fused["position_rms_error_mm"] < 1.0
    assert fused["orientation_rms_error_deg"] < 0.5
    assert fused["valid_fraction"] == 1.0
    # hand 2's sensor is ~5x noisier (Eq. A8 vs A7): its orientation error is the larger one
    assert h2["orientation_rms_error_deg"] > h1["orientation_rms_error_deg"]
    artifacts = write_outputs(dual_outcome, tmp_path)
    assert artifacts == ["trajectory.npz", "pose_errors.png", "pose_tracking.png"]
    assert (tmp_path / "pose_tracking.png").stat().st_size > 10_000
    assert np.load(tmp_path / "trajectory.npz")["fused_est"].shape == (
        len(dual_outcome.recorder),
        3,
    )


def test_dual_criteria_are_the_issue_s_bars_on_the_fused_estimate(dual_outcome):
    """Each criterion carries its metric's value, the bar and where the bar comes from; the
    NEES one judges the tracking part (the start draw taken out), not the whole estimate."""
    m = dual_outcome.metrics
    crit = {c.name: c for c in trial_criteria(dual_outcome.config, m)}
    assert set(crit) == {
        "fused.position_rms_error_mm",
        "fused.orientation_rms_error_deg",
        "fused.nees_given_start_in_interval_fraction",
    }
    assert crit["fused.position_rms_error_mm"].value == m["fused"]["position_rms_error_mm"]
    assert crit["fused.position_rms_error_mm"].bar == 1.0
    assert crit["fused.orientation_rms_error_deg"].bar == 0.5
    nees = crit["fused.nees_given_start_in_interval_fraction"]
    assert nees.value == m["fused"]["nees_given_start_in_interval_fraction"]
    assert (nees.bar, nees.comparison) == (0.9, ">=")
    assert all("issue 4" in c.description for c in crit.values())
    # the short script moves faster than the model errors were measured on: its creep is
    # larger than the tracker assumes, so its tracking part is judged inconsistent
    assert not nees.passed and nees.value < 0.9
    # a trial without estimates misses every criterion instead of passing by default
    assert not any(c.passed for c in trial_criteria(dual_outcome.config, {}))


def test_contact_model_error_is_creep_along_the_side_once_times_are_aligned(dual_outcome):
    """Against Truth at the estimates' state time, the rolling model's error on the true contact
    angles is creep along the object side; across it (penetration) it is a few um. Read at the
    rows' own time stamps, Truth lags the encoders by one physics step and the object seems to
    move across its sides with the pair's speed."""
    cfg, rec = dual_outcome.config, dual_outcome.recorder
    r = contact_model_residuals(cfg, rec)
    assert r["normal_rms_m"] < 1e-5
    assert r["tangent_rms_m"] > 2 * r["normal_rms_m"]
    # the same measure with Truth taken at its rows' time stamps: the object seems to move
    # across its sides, by the pair's speed times one physics step

    class Stamped:
        def __contains__(self, key):
            return key in rec

        def column(self, key):
            return rec.column("t" if key == "truth_t" else key)

    stamped = contact_model_residuals(cfg, Stamped())
    assert stamped["normal_rms_m"] > 3 * r["normal_rms_m"]


def test_a_12_n_shove_from_the_command_line_ends_the_run_saying_the_object_left_the_hands(
    tmp_path, capsys
):
    """``inhand run haptic-dual --slip-at 2.5 --shove 12``: the object is thrown out of the
    hands soon after the shove; the run ends there, failed (exit 0: it ran and was judged)."""
    argv = ["run", "haptic-dual", "--slip-at", "2.5", "--shove", "12", "--out", str(tmp_path)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "haptic-dual: noise paper, 12 N shove at 2.5 s, seed 0" in out
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["status"] == "failed" and doc["config"]["disturbance"]["shove_n"] == 12.0
    reason = doc["failure_reason"]
    assert re.fullmatch(r"the object left the hands at t = 2\.\d{3} s: .+", reason), reason
    assert 2.5 < float(reason.split("t = ")[1].split(" s")[0]) < 2.7
    assert f"status: failed ({reason})" in out


def test_interpolate_poses_unwraps_the_angle():
    rows = np.array([0.0, 1.0])
    poses = np.array([[0.0, 0.0, np.pi - 0.1], [1.0, 2.0, -np.pi + 0.1]])
    mid = interpolate_poses(rows, poses, np.array([0.5]))[0]
    assert mid[:2] == pytest.approx([0.5, 1.0])
    assert abs(mid[2]) == pytest.approx(np.pi)


def test_the_tracker_s_two_row_interpolation_is_interpolate_poses():
    rng = np.random.default_rng(4)
    for _ in range(200):
        t0 = float(rng.uniform(0, 1))
        t1 = t0 + float(rng.uniform(1e-4, 0.01))
        X0, X1 = rng.uniform(-4, 4, 3), rng.uniform(-4, 4, 3)
        t_q = float(rng.uniform(t0 - 0.005, t1 + 0.005))  # clamped outside the rows
        expected = interpolate_poses(np.array([t0, t1]), np.stack([X0, X1]), np.array([t_q]))[0]
        np.testing.assert_allclose(
            pose_between(t0, tuple(X0), t1, tuple(X1), t_q), expected, atol=1e-12
        )


def test_rolling_orientation_from_one_hand_follows_truth(tmp_path):
    out = run_trial(HapticConfig(mode="rolling", seed=1, motion=SHORT))
    m = out.metrics
    assert out.failure_reason == ""
    assert m["rolled_range_deg"] > 20  # rolled through both signs
    assert m["orientation_rms_error_deg"] <= 0.5
    (crit,) = trial_criteria(out.config, m)
    assert crit.name == "orientation_rms_error_deg" and crit.bar == 0.5 and crit.passed
    assert write_outputs(out, tmp_path) == ["trajectory.npz", "orientation.png"]
    assert (tmp_path / "orientation.png").stat().st_size > 10_000


def _hand_object_distances(out):
    """Each hand's centre to the object's centre per recorded row, m (truth, encoders' FK)."""
    rec = out.recorder
    p = rec.column("truth_pose")[:, :2]
    return np.array([np.linalg.norm(rec.column(f"{k}_pose")[:, :2] - p, axis=1) for k in HAND_KEYS])


def test_the_default_shove_slips_the_object_along_the_hands_and_they_keep_it():
    """The --slip-at shove (4 N for 50 ms, the world's): the object slips on the hands (fast,
    for the rolling tracker) and the grasp holds it: from t0 to the end both hand centres stay
    within the contact distance of the object's (w/2 + r0 = 90 mm across, plus the contact's
    offset along the side), and the tracked pose degrades after the slip, over hundreds of valid
    samples; before it the metrics are those of an undisturbed trial."""
    cfg = HapticConfig(
        mode="dual", seed=3, motion=SHORT, disturbance=DisturbanceConfig(slip_at_s=1.2)
    )
    out = run_trial(cfg)
    assert out.failure_reason == "" and out.error is None
    t = out.recorder.column("t")
    assert t[-1] >= cfg.duration_s - 0.01  # ran to the end of the script
    held = t >= cfg.t0_s
    dist = _hand_object_distances(out)[:, held]
    assert dist.max() < 0.1  # the hands' reach (r0 + bounding radius) is 141 mm
    for k in HAND_KEYS:  # held again at the end
        assert out.recorder.column(f"{k}_contact_truth")[-1] > 0
    m, fused = out.metrics, out.metrics["fused"]
    assert m["max_slip_speed_mm_s"] > 50
    assert fused["valid_fraction"] == 1.0 and fused["position_rms_error_mm"] < 1.0
    assert fused["n_samples_after_slip"] > 200 and fused["valid_fraction_after_slip"] > 0.9
    assert fused["position_rms_error_mm_after_slip"] > 2.0  # it slipped, the tracker rolled
    assert fused["nees_median_after_slip"] > 20


def test_an_object_shoved_out_of_the_hands_ends_the_run_as_failed_with_the_reason(tmp_path):
    """A 15 N shove (4-6 times what the grasp holds along the object's sides) throws it out of
    the hands: the run stops there, status failed with a reason a person reads, and the rows up
    to then are written (metrics, trajectory, plots)."""
    cfg = HapticConfig(
        mode="dual",
        seed=3,
        motion=SHORT,
        disturbance=DisturbanceConfig(slip_at_s=1.2, shove_n=15.0),
    )
    report = run_experiment(HapticDualExperiment(), cfg, tmp_path, echo=False)
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["status"] == "failed" and report.exit_code == 0
    reason = doc["failure_reason"]
    assert re.fullmatch(r"the object left the hands at t = 1\.\d{3} s: .+", reason), reason
    t_left = float(reason.split("t = ")[1].split(" s")[0])
    assert 1.2 < t_left < 1.4  # soon after the shove, long before the script's end (2.5 s)
    assert doc["metrics"]["sim_time_s"] == pytest.approx(t_left, abs=0.006)
    assert doc["metrics"]["fused"]["n_samples"] > 50  # the tracked rows before the shove
    traj = np.load(tmp_path / "trajectory.npz")
    assert traj["t"][-1] == pytest.approx(t_left)
    p = traj["truth_pose"][-1, :2]
    reach = cfg.scene.robot.hand_radius_m + report.outcome.data.world.obj.bounding_radius
    far = max(np.linalg.norm(traj[f"{k}_pose"][-1, :2] - p) for k in HAND_KEYS)
    assert far > reach  # the truth at the last row: out of a hand's reach
    assert {"pose_errors.png", "pose_tracking.png"} <= set(doc["artifacts"])


@pytest.mark.parametrize(
    ("contacts", "positions", "needle"),
    [
        # neither hand touches for 0.1 s (20 ticks): lost
        ([(True, True)] * 5 + [(False, False)] * 25, None, "neither hand has touched it since"),
        # chatter: touches every few ticks, never 0.1 s without: held
        ([(True, False), (False, False), (False, False), (False, True)] * 10, None, ""),
        # out of reach of hand 2: lost at once, contacts or not
        ([(True, True)] * 30, 0.15, "from hand 2's, beyond the 141 mm"),
    ],
)
def test_the_hold_watch_judges_contact_time_and_reach(contacts, positions, needle):
    check = HoldCheck(start_s=1.0, end_s=2.0, reach_m=0.141)
    watch = HoldWatch(check)
    reason = ""
    for k, c in enumerate(contacts):
        t = 1.0 + 0.005 * k
        p2 = np.array([positions if positions is not None and k >= 10 else 0.09, 0.0])
        reason = watch.update(t, np.zeros(3), (np.array([-0.09, 0.0]), p2), c)
    assert (needle in reason) if needle else reason == ""
    if needle:
        assert reason.startswith("the object left the hands at t = ")


def test_the_hold_watch_ignores_the_open_hands_before_t0_and_after_the_release():
    watch = HoldWatch(HoldCheck(start_s=1.0, end_s=2.0, reach_m=0.141))
    far = (np.array([1.0, 0.0]), np.array([-1.0, 0.0]))
    for t in (*np.arange(0.0, 1.0, 0.005), *np.arange(2.005, 3.0, 0.005)):
        assert watch.update(float(t), np.zeros(3), far, (False, False)) == ""


def test_script_starts_open_and_squeezes_at_t0():
    cfg = HapticConfig(mode="dual")
    task = build_task(cfg)
    start, t0 = task.at(0.0), task.at(cfg.t0_s)
    assert start.squeeze_n == 0.0 and t0.squeeze_n == cfg.motion.squeeze_n
    width = cfg.scene.object_width_m
    assert start.separation_m == pytest.approx(width + 0.1 + 2 * cfg.motion.open_gap_m)
    assert task.duration_s == pytest.approx(cfg.duration_s)


@pytest.mark.parametrize(
    ("build", "needle"),
    [
        (lambda: HapticConfig(sensors=SensorsConfig(noise="loud")), "loud"),  # type: ignore[arg-type]
        (lambda: HapticConfig(disturbance=DisturbanceConfig(slip_at_s=99.0)), "99"),
        (lambda: DisturbanceConfig(slip_at_s=-1.0), r"DisturbanceConfig\.slip_at_s.*-1\.0"),
        (lambda: HapticConfig(control_dt=0.0015), "0.0015"),
        (
            lambda: HapticConfig(estimator=EstimatorConfig(init_window_s=1.0)),
            r"estimator\.init_window_s 1\.0 s must be shorter than motion\.settle_s",
        ),
        (lambda: SceneConfig(object_mass_kg=0.0), r"SceneConfig\.object_mass_kg.*> 0, got 0\.0"),
        (lambda: MotionConfig(translate_mm=(0.0, 70.0)), r"MotionConfig\.translate_mm"),
        (lambda: MotionConfig(roll_deg=0.0), r"MotionConfig\.roll_deg"),
        (lambda: EstimatorConfig(slip_std_m=-1e-6), r"EstimatorConfig\.slip_std_m"),
        (lambda: HapticConfig(seed=-2), r"HapticConfig\.seed.*-2"),
        (lambda: HapticConfig(motion=SceneConfig()), "HapticConfig.motion must be a MotionConfig"),  # type: ignore[arg-type]
        (lambda: HapticBenchConfig(seed=1), "differs from trial.seed 0"),
        (lambda: HapticBenchConfig(trial=HapticConfig(mode="rolling")), "dual HapticConfig"),
    ],
)
def test_bad_configs_name_the_value(build, needle):
    with pytest.raises(ConfigError, match=needle):
        build()


def test_the_cli_options_land_in_their_sub_configs_and_nothing_else_changes():
    exp = HapticDualExperiment()
    parser = argparse.ArgumentParser()
    parser.add_argument("--seed", type=int, default=0)
    exp.add_arguments(parser)
    argv = [
        "--seed",
        "4",
        "--noise",
        "x10",
        "--slip-at",
        "2.5",
        "--squeeze",
        "4",
        "--fusion",
        "joint",
        "--shove",
        "7",
    ]
    config = exp.config_from_args(parser.parse_args(argv))
    expected = HapticConfig(
        mode="dual",
        seed=4,
        motion=MotionConfig(squeeze_n=4.0),
        sensors=SensorsConfig(noise="x10"),
        estimator=EstimatorConfig(joint_fusion=True),
        disturbance=DisturbanceConfig(slip_at_s=2.5, shove_n=7.0),
    )
    assert config == expected
    assert exp.config_from_args(parser.parse_args([])) == exp.default_config()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--noise", "x3"], "x3"),
        (["--slip-at", "-1"], "-1"),
        (["--squeeze", "0"], "squeeze"),
        (["--slip-at", "2.5", "--shove", "nan"], "--shove nan N not allowed"),
        (["--slip-at", "2.5", "--shove", "-1"], "--shove -1 N not allowed"),
        (["--slip-at", "2.5", "--shove", "inf"], "--shove inf N not allowed"),
        (["--shove", "12"], "--shove 12 needs --slip-at"),
    ],
)
def test_cli_bad_input_exits_2_naming_the_value(argv, needle, capsys, tmp_path):
    assert main(["run", "haptic-dual", *argv, "--out", str(tmp_path)]) == 2
    assert needle in capsys.readouterr().err


def test_noise_modes_change_only_the_sensors(dual_outcome):
    cov = [np.asarray(c.covariance_matrix) for c in dual_outcome.world.ft_configs]
    assert cov[1][0, 0] > 20 * cov[0][0, 0]  # paper: A8 on arm 2, A7 on arm 1
    world10 = run_trial.__globals__["build_world"](
        HapticConfig(sensors=SensorsConfig(noise="x10")), np.random.default_rng(0)
    )
    np.testing.assert_allclose(world10.ft_configs[0].covariance_matrix, 100 * cov[0])


def test_a_control_period_shorter_than_the_wrench_delay_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"control_dt 0\.001 s is shorter"):
        run_trial(HapticConfig(mode="dual", control_dt=0.001))


def test_the_bench_times_the_trials_own_tracker_once_per_fused_update():
    config = HapticConfig(mode="dual", seed=3, motion=SHORT)
    figures = bench_haptic(config)
    assert figures["bare_step_us"] > 0
    assert 0 < figures["tracker_update_p50_us"] <= figures["tracker_update_p99_us"]
    # one timed update per fused estimate: every control tick from t0 to the end
    expected = (config.duration_s - config.t0_s) / config.control_dt
    assert figures["updates"] == pytest.approx(expected, abs=2)


def test_an_interrupted_trial_keeps_its_rows_and_plots(tmp_path, monkeypatch):
    """Ctrl-C in the loop: the skeleton writes status interrupted with the metrics of the rows
    recorded so far, and their plots."""
    import inhand.experiments.haptic.run as run_module

    calls = {"n": 0}
    real = run_module.update_haptic_tracker

    def interrupt_late(state, readings):
        calls["n"] += 1
        if calls["n"] == 250:  # after t0 (200 ticks at 5 ms), before the end
            raise KeyboardInterrupt
        return real(state, readings)

    monkeypatch.setattr(run_module, "update_haptic_tracker", interrupt_late)
    config = HapticConfig(mode="dual", seed=3, motion=SHORT)
    report = run_experiment(HapticDualExperiment(), config, tmp_path, echo=False)
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["status"] == "interrupted" and report.exit_code == 130
    assert doc["failure_reason"] == "interrupted by the user (Ctrl-C)"
    # 140 ticks of 5 ms to t0 = 0.7 s, then the tracked ticks up to the 250th, none after
    assert doc["metrics"]["fused"]["n_samples"] == pytest.approx(109, abs=2)
    assert doc["metrics"]["sim_time_s"] == pytest.approx(249 * config.control_dt, abs=0.006)
    assert set(doc["artifacts"]) == {"trajectory.npz", "pose_errors.png", "pose_tracking.png"}


def test_each_wrist_sensor_reads_the_opposite_of_mujocos_own_sensors_while_squeezing(
    dual_outcome,
):
    """The arm model's MuJoCo force / torque sensors are an independent check of the sign and
    frame of the F/T chain, on the real arm in contact with the object (not a test rig)."""
    world = dual_outcome.world
    model, data = world.model, world.plant.data
    for i, cfg in enumerate(world.ft_configs):
        raw = WristFTSensor(dataclasses.replace(cfg, compensate_inertia=False), model)
        w_S = raw.ideal_wrench_S(data)
        assert np.linalg.norm(w_S[:3]) > 1.0  # squeezing the object
        np.testing.assert_allclose(w_S[:3], -data.sensor(FT_FORCE_SENSORS[i]).data, atol=1e-9)
        np.testing.assert_allclose(w_S[3:], -data.sensor(FT_TORQUE_SENSORS[i]).data, atol=1e-9)


def test_the_tracker_starts_from_the_motion_capture_with_its_covariance(dual_outcome):
    """The start pose is a measurement (off truth by a fraction of a mm) whose covariance is the
    motion capture's, and the estimates carry it."""
    start = dual_outcome.metrics["start"]
    assert 0.0 < start["position_error_mm"] < 2.0 and start["nees"] > 0.0
    rec, mocap = dual_outcome.recorder, dual_outcome.config.sensors.mocap
    S0 = rec.column("start_cov")[-1]
    std = [mocap.position_std_m, mocap.position_std_m, np.radians(mocap.yaw_std_deg)]
    np.testing.assert_allclose(np.sqrt(np.diag(S0)), std, rtol=1e-9)
    for key in ("hand1", "hand2", "fused"):
        assert np.all(np.diagonal(rec.column(f"{key}_cov")[-1]) >= np.diag(S0) * (1 - 1e-9))


def test_the_tracker_is_configured_from_robot_and_sensor_numbers_only(dual_outcome):
    """Nothing in the tracker's configuration comes from the simulator or the experiment."""
    config = tracker_config(dual_outcome.config, dual_outcome.world)
    seen: list[str] = []

    def walk(v: object) -> None:
        seen.append(type(v).__module__)
        if dataclasses.is_dataclass(v):
            for f in dataclasses.fields(v):
                walk(getattr(v, f.name))
        elif isinstance(v, (tuple, list)):
            for x in v:
                walk(x)

    walk(config)
    bad = [m for m in seen if m.startswith(("mujoco", "inhand.sim", "inhand.experiments"))]
    assert not bad and "inhand.estimation.start_pose" in seen


def test_headline_and_figure_titles_name_the_shove_by_force_and_time():
    from inhand.experiments.haptic.outputs import run_title

    plain = HapticConfig(mode="dual")
    shoved = HapticConfig(mode="dual", disturbance=DisturbanceConfig(slip_at_s=2.5, shove_n=12.0))
    for text in (run_title(plain), HapticDualExperiment().headline(plain)):
        assert "no shove" in text and "None" not in text, text
    for text in (run_title(shoved), HapticDualExperiment().headline(shoved)):
        assert "12 N shove at 2.5 s" in text, text
