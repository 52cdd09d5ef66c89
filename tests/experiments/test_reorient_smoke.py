"""The reorient experiment end to end, short: one trial, its outputs, determinism, the CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from inhand.cli.main import main
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.outputs import write_outputs
from inhand.experiments.reorient.run import TrialOutcome, run_trial

CONFIG = ReorientExperimentConfig(angle_deg=5.0, rotation_time_limit_s=2.0)
TOP_KEYS = {"experiment", "status", "failure_reason", "seed", "config", "object", "versions"}
METRIC_KEYS = {
    "commanded_angle_deg",
    "achieved_angle_deg",
    "off_axis_deg",
    "dropped",
    "force_rms_error_n",
    "estimated_angle_deg",
    "rotation_rate_deg_s",
    "peak_force_n",
    "max_slip_mm",
    "sim_time_s",
    "wall_time_s",
}


@pytest.fixture(scope="module")
def outcome() -> TrialOutcome:
    return run_trial(CONFIG)


def test_result_document_has_every_required_key(outcome: TrialOutcome) -> None:
    doc = outcome.result.to_dict()
    assert doc.keys() >= TOP_KEYS
    assert doc["experiment"] == "reorient"
    # the trial's own verdict is the suite's success criterion on its metrics
    assert doc["status"] == ("ok" if doc["metrics"]["success"] else "failed")
    assert (doc["failure_reason"] == "") == (doc["status"] == "ok"), doc["failure_reason"]
    assert doc["seed"] == CONFIG.seed == 0
    assert doc["config"]["angle_deg"] == 5.0
    assert doc["config"]["axis_W"] == [1.0, 0.0, 0.0]
    assert doc["config"]["controller"]["feedback"] == "touch"
    assert doc["object"]["name"] == "cube_50"
    assert {"python", "mujoco", "numpy"} <= doc["versions"].keys()
    metrics = doc["metrics"]
    assert metrics.keys() >= METRIC_KEYS
    for key in METRIC_KEYS - {"dropped"}:
        assert isinstance(metrics[key], float) and math.isfinite(metrics[key]), key
    assert isinstance(metrics["dropped"], bool)
    json.dumps(doc, allow_nan=False)  # strict JSON: no NaN anywhere


def test_the_grasp_was_acquired_and_the_object_turned_about_the_axis(
    outcome: TrialOutcome,
) -> None:
    rec = outcome.recorder
    phase = np.array(rec.strings("phase"))
    status = np.array(rec.strings("status"))
    assert {"grasp", "settle", "rotate", "hold"} <= set(phase)
    assert status[phase == "grasp"][-1] == "holding", "the grasp phase ended without HOLDING"
    # every finger touches the object (truth) through the rotation
    contacts = rec.column("n_contacts")[phase == "rotate"]
    assert np.all(contacts >= 3) and np.mean(contacts == 4) > 0.95
    for key in ("estimated_angle_deg", "commanded_angle_deg", "odometry_slip_m"):
        assert np.all(np.isfinite(rec.column(key)[phase == "rotate"])), key
    m = outcome.result.metrics
    assert m["dropped"] is False
    assert m["commanded_angle_deg"] == 5.0
    # the object turned the commanded way by a clear margin and not by more than asked for
    assert 1.0 < m["achieved_angle_deg"] < 1.2 * 5.0
    assert m["off_axis_deg"] < 20.0
    # the contact forces stay near f_d: not crushed, not released
    assert 0.5 * CONFIG.controller.keeping.f_desired_n < m["peak_force_n"] < 40.0
    assert 0.0 <= m["force_rms_error_n"] < CONFIG.controller.keeping.f_desired_n
    t = rec.column("t")
    assert m["sim_time_s"] == pytest.approx(float(t[-1]))
    assert m["sim_time_s"] < (
        CONFIG.handover.grasp_time_limit_s
        + CONFIG.handover.release_settle_s
        + 2.0
        + CONFIG.handover.final_hold_s
        + 0.05
    )
    rot_t = t[phase == "rotate"]
    assert m["rotation_rate_deg_s"] == pytest.approx(
        m["achieved_angle_deg"] / (rot_t[-1] - rot_t[0]), rel=1e-9
    )
    if m["controller_status"] == "done":  # TOUCH stops on the estimate within its tolerance
        tol = CONFIG.controller.stopping.done_tolerance_deg
        assert abs(m["estimated_angle_deg"] - 5.0) <= tol + 1e-6
    assert m["wall_time_s"] > 0.0


def test_write_outputs_writes_the_trajectory_and_plots(
    outcome: TrialOutcome, tmp_path: Path
) -> None:
    artifacts = write_outputs(outcome, tmp_path)
    assert artifacts == ["trajectory.npz", "forces.png", "rotation.png"]
    for name in artifacts:
        assert (tmp_path / name).is_file(), name
    for png in ("forces.png", "rotation.png"):
        data = (tmp_path / png).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, png
    with np.load(tmp_path / "trajectory.npz") as npz:
        n = len(outcome.recorder)
        assert npz["t"].shape == (n,)
        assert npz["q_command_rad"].shape == (n, 16)
        achieved = outcome.recorder.column("achieved_deg")
        assert np.array_equal(npz["achieved_deg"], achieved, equal_nan=True)
        assert set(npz["phase"].tolist()) >= {"grasp", "rotate"}


def test_the_same_seed_gives_the_same_trial(outcome: TrialOutcome) -> None:
    again = run_trial(CONFIG)
    assert len(again.recorder) == len(outcome.recorder)
    for key in ("achieved_deg", "q_command_rad", "q_measured_rad", "force_thumb_n"):
        a, b = again.recorder.column(key), outcome.recorder.column(key)
        assert np.array_equal(a, b, equal_nan=True), key
    assert (
        again.result.metrics["achieved_angle_deg"] == outcome.result.metrics["achieved_angle_deg"]
    )
    assert again.result.status == outcome.result.status


def test_cli_runs_a_short_reorientation(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    # the rotation time limit follows from the angle: 3 x 5 deg / (0.05 deg x 100 Hz) + 2 s = 5 s
    assert main(["run", "reorient", "--angle", "5", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "results.json").read_text())
    # ok exactly when every criterion passed; each criterion judges the metric of its name
    assert doc["status"] == ("ok" if all(c["passed"] for c in doc["criteria"]) else "failed")
    by_name = {c["name"]: c for c in doc["criteria"]}
    assert by_name["achieved_fraction"]["value"] == doc["metrics"]["achieved_fraction"]
    assert by_name["off_axis_deg"]["value"] == doc["metrics"]["off_axis_deg"]
    assert by_name["not_dropped"]["value"] is (not doc["metrics"]["dropped"])
    assert {"trajectory.npz", "forces.png", "rotation.png"} <= set(doc["artifacts"])
    assert doc["experiment"] == "reorient"
    assert doc["config"]["angle_deg"] == 5.0
    assert doc["metrics"].keys() >= METRIC_KEYS
    assert (tmp_path / "trajectory.npz").is_file()
    assert not (tmp_path / "error.log").exists()
    out = capsys.readouterr().out
    assert f"status: {doc['status']}" in out


def test_cli_video_writes_an_mp4_of_the_trial(tmp_path: Path) -> None:
    argv = ["run", "reorient", "--angle", "2", "--video", "--out", str(tmp_path)]
    assert main(argv) == 0
    doc = json.loads((tmp_path / "results.json").read_text())
    assert "reorient.mp4" in doc["artifacts"]
    import imageio.v3 as iio

    frames = iio.imread(tmp_path / "reorient.mp4", index=None)
    # 30 frames per simulated second over the whole trial, and the hand is on them (not black)
    assert frames.shape[0] >= 0.9 * 30 * doc["metrics"]["sim_time_s"]
    assert frames.shape[1:3] == (360, 480)
    assert frames.mean() > 20.0
