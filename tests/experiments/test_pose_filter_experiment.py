"""The pose-filter experiment end to end, short: outputs, physics of the numbers, criteria, the
sensors bench, the CLI."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is first imported: headless EGL

import json
import math

import numpy as np
import pytest

from inhand.cli.main import main
from inhand.errors import ConfigError
from inhand.experiments.registry import get_experiment
from inhand.experiments.sensing.bench import (
    SENSORS,
    SensorsBench,
    SensorsBenchConfig,
    bench_fiducial_camera,
)
from inhand.experiments.sensing.pose_filter import (
    AXES,
    REDUCTION_BAR,
    PoseFilterConfig,
    PoseFilterExperiment,
)
from inhand.experiments.skeleton import Outcome, run_experiment


@pytest.fixture(scope="module")
def outcome(tmp_path_factory):
    out = tmp_path_factory.mktemp("pose_filter")
    config = PoseFilterConfig(frames=20, window=4, seed=3)
    return out, run_experiment(PoseFilterExperiment(), config, out, echo=False).outcome


def test_it_writes_results_and_pictures(outcome) -> None:
    out, _ = outcome
    doc = json.loads((out / "results.json").read_text())
    assert doc["experiment"] == "pose-filter" and doc["seed"] == 3
    assert doc["config"]["window"] == 4
    for name in ("detection_overlay.png", "pose_series.png"):
        assert (out / name).stat().st_size > 10_000
        assert name in doc["artifacts"]
    m = doc["metrics"]
    assert m["frames"] == 20 and m["detected"] == 20
    for key in ("raw_std", "filtered_std", "reduction", "raw_mean_error", "paper_raw_std"):
        assert set(m[key]) == set(AXES)
    assert m["paper_raw_std"]["x_cm"] == 0.052


def test_the_numbers_behave_like_a_camera(outcome) -> None:
    _, o = outcome
    m = o.metrics
    raw, filt = m["raw_std"], m["filtered_std"]
    # Filtering helps on every axis (4 samples: about sqrt(4) = 2 for white noise).
    assert all(filt[k] < raw[k] / 1.4 for k in AXES), m["reduction"]
    # Depth (z, the optical axis) dominates the position spread, and the in-plane rotation
    # (about the optical axis) is the best determined angle.
    assert raw["z_cm"] > 5 * max(raw["x_cm"], raw["y_cm"])
    assert raw["yaw_deg"] < min(raw["roll_deg"], raw["pitch_deg"])
    # Sub-millimetre spread of a 6 cm tag at 0.8 m, but not zero.
    assert 1e-4 < raw["z_cm"] < 0.1
    # The fast sensor's profile is fitted to the camera: the spread its own samples show (an
    # independent draw) is the camera's, within what 20 samples can tell (std of a std ~16 %).
    assert len(o.data.fast_errors) == 20
    fast = m["fast_sensor_std"]
    assert all(0.4 * raw[k] < fast[k] < 2.5 * raw[k] for k in AXES), (fast, raw)


def test_criteria_are_the_per_axis_reductions(outcome) -> None:
    out, o = outcome
    doc = json.loads((out / "results.json").read_text())
    crit = {c["name"]: c for c in doc["criteria"]}
    assert sorted(crit) == sorted(f"reduction_{k}" for k in AXES)
    for k in AXES:
        c = crit[f"reduction_{k}"]
        assert c["value"] == pytest.approx(o.metrics["reduction"][k])
        assert c["bar"] == REDUCTION_BAR and c["passed"] == (c["value"] >= REDUCTION_BAR)
    missed = [c["name"] for c in doc["criteria"] if not c["passed"]]
    assert (doc["status"] == "failed") == bool(missed)
    assert all(name in doc["failure_reason"] for name in missed)


def test_registered_and_its_bench_reports_each_cost_and_their_ratio() -> None:
    # (timings are compared in `inhand bench sensors`, never in a test: only their form here)
    entry = get_experiment("pose-filter")
    assert entry.default_config().window == 10
    figures = bench_fiducial_camera(PoseFilterConfig(frames=6, window=4), fast_samples=50)
    for key in ("camera_sample_us", "fast_sensor_sample_us", "bare_step_us"):
        assert np.isfinite(figures[key]) and figures[key] > 0, key
    assert figures["camera_over_fast"] == pytest.approx(
        figures["camera_sample_us"] / figures["fast_sensor_sample_us"]
    )


def test_the_sensors_bench_criteria_catch_a_missing_or_bad_figure() -> None:
    bench, cfg = SensorsBench(), SensorsBenchConfig()
    good = {f"{s}.{k}": 3.0 for s in SENSORS for k in ("a_us", "b_us")}
    good["fiducial_camera.camera_over_fast"] = 300.0
    assert all(c.passed for c in bench.criteria(cfg, Outcome(metrics=good)))
    for bad_value in (0.0, -1.0, math.nan, math.inf):
        bad = good | {"optical_dome.a_us": bad_value}
        verdict = {c.name: c.passed for c in bench.criteria(cfg, Outcome(metrics=bad))}
        assert [n for n, ok in verdict.items() if not ok] == [
            "optical_dome_figures_finite_positive"
        ]
    missing = {k: v for k, v in good.items() if not k.startswith("tactile_array.")}
    verdict = {c.name: c.passed for c in bench.criteria(cfg, Outcome(metrics=missing))}
    assert not verdict["tactile_array_figures_finite_positive"]
    slow_fast = good | {"fiducial_camera.camera_over_fast": 0.5}
    verdict = {c.name: c.passed for c in bench.criteria(cfg, Outcome(metrics=slow_fast))}
    assert not verdict["fiducial_camera.camera_over_fast"]


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--frames", "3"], "--frames 3"),
        (["--window", "0"], "--window"),
        (["--frames", "200000"], "200000"),
    ],
)
def test_bad_input_exits_2_naming_the_value(argv, needle, tmp_path, capsys) -> None:
    assert main(["run", "pose-filter", *argv, "--out", str(tmp_path)]) == 2
    assert needle in capsys.readouterr().err


def test_config_rejects_a_tag_larger_than_the_face() -> None:
    with pytest.raises(ConfigError, match="tag_size_m"):
        PoseFilterConfig(tag_size_m=0.2)
    with pytest.raises(ConfigError, match="camera_frames"):
        SensorsBenchConfig(camera_frames=3)
