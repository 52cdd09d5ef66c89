"""``inhand sweep reorient``: its options, its grid of trials and seeds, and its table, summary and
figure on stand-in trials (the real trials run in test_every_experiment's smoke sweep)."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from types import SimpleNamespace

import jsonschema
import numpy as np
import pytest

import inhand.experiments.reorient.suite as suite
from inhand.cli.main import main
from inhand.cli.runs import find_runs
from inhand.control.circular_reorientation import FeedbackMode
from inhand.experiments.reorient.suite import SuiteConfig, suite_trials
from inhand.experiments.reorient.sweep import (
    ReorientSweepConfig,
    ReorientSweepExperiment,
    point_summaries,
    sweep_jobs,
)
from inhand.experiments.reorient.sweep_params import parse_param
from inhand.experiments.results import ExperimentResult, wilson_interval
from inhand.experiments.schema import RESULTS_SCHEMA
from inhand.experiments.sweep.figure import sweep_figure
from inhand.viz.sweep import draw_sweep


@pytest.mark.parametrize(
    ("param", "words"),
    [
        ("speed=2,5", ["unknown --param name 'speed'", "angle_deg", "rotation_speed_deg_s"]),
        ("controller.gain=1", ["'gain'", "orientation_weight"]),
        ("rotation_speed_deg_s=2,fast", ["rotation_speed_deg_s", "'fast'"]),
        ("rotation_speed_deg_s=-2", ["'-2'", "> 0"]),
        ("angle_deg=5,0", ["angle_deg=0", "angle 0"]),
        ("object=random,teapot", ["object_name=teapot", "cube_50"]),
        ("axis=w", ["axis_W=w"]),
        ("feedback=touch,loud", ["'loud'", "none, touch"]),
        ("seed=1,2", ["'seed' cannot be swept"]),
        ("rotation_speed_deg_s", ["NAME=V1,V2"]),
        ("controller.control_dt=0.02", ["controller.control_dt=0.02", "grasp.control_dt"]),
    ],
)
def test_a_bad_param_exits_2_naming_it(param, words, capsys, tmp_path) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "run"
    assert main(["sweep", "reorient", "--param", param, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("inhand: error: ")
    for word in words:
        assert word in err
    assert not out.exists()  # refused before anything ran


def test_a_sweep_without_params_or_of_unknown_kind_exits_2(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["sweep", "reorient"]) == 2
    assert "at least one --param" in capsys.readouterr().err
    assert main(["sweep", "grasp", "--param", "angle_deg=2"]) == 2
    assert "unknown sweep 'grasp'; available: reorient" in capsys.readouterr().err


def test_the_sweeps_help_shows_its_defaults(capsys) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(SystemExit) as stop:
        main(["sweep", "reorient", "--help"])
    assert stop.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    for shown in ("--param NAME=V1,V2,...", "trials per grid point (default: 10)", "(default: 0)"):
        assert shown in out
    assert main(["sweep", "--help"]) == 0
    assert "\n  reorient " in capsys.readouterr().out


def test_rotation_speed_sets_the_step_per_tick_and_aliases_name_their_settings() -> None:
    config = ReorientSweepConfig(
        params=(
            parse_param("rotation_speed_deg_s=2,5,10"),
            parse_param("object=random,cube_50"),
            parse_param("axis=random,y"),
            parse_param("feedback=none"),
        ),
        trials=2,
    )
    assert [p.name for p in config.params] == [
        "rotation_speed_deg_s", "object_name", "axis_W", "controller.feedback",
    ]  # fmt: skip
    jobs = sweep_jobs(config)
    assert len(jobs) == 3 * 2 * 2 * 1 * 2  # points x trials
    drawn = suite_trials(SuiteConfig(trials=2, angle_deg=20.0, seed=0))
    for job in jobs:
        cells = dict(job.cells)
        cfg = job.config
        # 10 ms control period: 2 deg/s is 0.02 deg per tick
        assert cfg.controller.speed.step_deg == pytest.approx(cells["rotation_speed_deg_s"] * 0.01)
        assert cfg.object_name == cells["object_name"]
        want_axis = drawn[job.trial].axis_W if cells["axis_W"] == "random" else (0.0, 1.0, 0.0)
        assert cfg.axis_W == want_axis
        assert cfg.feedback is FeedbackMode.NONE
        assert cfg.angle_deg == 20.0  # the suite's angle where it is not swept


def test_the_grid_runs_the_same_seeds_and_draws_at_every_point() -> None:
    config = ReorientSweepConfig(
        params=(parse_param("rotation_speed_deg_s=2,5,10"), parse_param("angle_deg=2,4")),
        trials=3,
        seed=4,
    )
    jobs = sweep_jobs(config)
    points = sorted({j.point for j in jobs})
    assert points == list(range(6))
    # the product, first parameter slowest
    assert [dict(j.cells) for j in jobs[:6]] == [
        {"rotation_speed_deg_s": s, "angle_deg": a} for s in (2.0, 5.0, 10.0) for a in (2.0, 4.0)
    ]
    by_point = {k: [j for j in jobs if j.point == k] for k in points}
    seeds = {k: [j.config.seed for j in js] for k, js in by_point.items()}
    assert seeds[0] == [4000, 4001, 4002]  # the suite's seeds: distinct per trial
    assert all(s == seeds[0] for s in seeds.values())  # the same at every point
    axes = {k: [j.config.axis_W for j in js] for k, js in by_point.items()}
    assert len(set(axes[0])) == 3 and all(a == axes[0] for a in axes.values())
    suite_axes = [c.axis_W for c in suite_trials(SuiteConfig(trials=3, seed=4))]
    assert axes[0] == suite_axes


def _fake_trial(cfg):  # type: ignore[no-untyped-def]
    """Trial i succeeds when i < a speed-dependent count: 2 deg/s 3 of 4, 5 deg/s 2, 10 deg/s 0;
    with angle 4 deg one fewer."""
    i = cfg.seed % 1000
    speed = cfg.controller.speed.step_deg / cfg.control_dt
    wins = {2.0: 3, 5.0: 2, 10.0: 0}[round(speed, 6)] - (cfg.angle_deg == 4.0)
    ok = i < wins
    metrics = {"success": ok, "achieved_angle_deg": cfg.angle_deg * (1.0 if ok else 0.5),
               "off_axis_deg": 1.0, "estimated_angle_deg": cfg.angle_deg, "dropped": False,
               "broken": False, "force_rms_error_n": 0.4, "controller_status": "done",
               "grasp_settled": True}  # fmt: skip
    result = ExperimentResult(
        experiment="reorient", status="ok" if ok else "failed",
        failure_reason="" if ok else "goal missed", seed=cfg.seed, config=cfg,
        object={"shape": "box"}, metrics=metrics,
    )  # fmt: skip
    return SimpleNamespace(result=result)


@pytest.fixture(scope="module")
def fake_sweep(tmp_path_factory):  # type: ignore[no-untyped-def]
    out = tmp_path_factory.mktemp("sweep") / "run"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(suite, "run_trial", _fake_trial)
        argv = ["sweep", "reorient", "--param", "rotation_speed_deg_s=2,5,10", "--param",
                "angle_deg=2,4", "--trials", "4", "--seed", "1", "--workers", "1",
                "--out", str(out)]  # fmt: skip
        assert main(argv) == 0
    return out


def _csv(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_the_table_has_one_row_per_trial_and_point(fake_sweep) -> None:  # type: ignore[no-untyped-def]
    rows = _csv(fake_sweep / "sweep.csv")
    lines = [json.loads(s) for s in (fake_sweep / "sweep.jsonl").read_text().splitlines()]
    assert len(rows) == len(lines) == 6 * 4
    assert [r["seed"] for r in rows] == [str(1000 + i) for i in range(4) for _ in range(6)]
    assert [float(r["rotation_speed_deg_s"]) for r in rows] == [
        lin["rotation_speed_deg_s"] for lin in lines
    ]
    assert [r["success"] == "True" for r in rows] == [lin["success"] for lin in lines]


def test_the_summary_per_point_is_the_rows_success_rate(fake_sweep) -> None:  # type: ignore[no-untyped-def]
    rows = _csv(fake_sweep / "sweep.csv")
    points = _csv(fake_sweep / "sweep_points.csv")
    assert len(points) == 6
    for p in points:
        mine = [r for r in rows if r["point"] == p["point"]]
        assert {r["rotation_speed_deg_s"] for r in mine} == {p["rotation_speed_deg_s"]}
        k = sum(r["success"] == "True" for r in mine)
        assert (int(p["successes"]), int(p["trials"])) == (k, 4)
        assert float(p["success_rate"]) == pytest.approx(k / 4)
        lo, hi = wilson_interval(k, 4)
        assert (float(p["wilson95_low"]), float(p["wilson95_high"])) == pytest.approx((lo, hi))
    # the plan: 2 deg/s 3 of 4 (2 deg) and 2 of 4 (4 deg); 10 deg/s none
    assert [int(p["successes"]) for p in points] == [3, 2, 2, 1, 0, 0]


def test_results_json_lists_the_sweep_and_validates(fake_sweep) -> None:  # type: ignore[no-untyped-def]
    doc = json.loads((fake_sweep / "results.json").read_text())
    jsonschema.validate(doc, RESULTS_SCHEMA)
    assert (doc["experiment"], doc["status"]) == ("reorient-sweep", "ok")
    assert doc["manifest"]["command"][:3] == ["inhand", "sweep", "reorient"]
    m = doc["metrics"]
    assert (m["grid_points"], m["runs"], m["errored_trials"]) == (6, 24, 0)
    assert m["success_rate"] == pytest.approx(8 / 24)
    assert [c["successes"] for c in m["marginals"]["rotation_speed_deg_s"]] == [5, 3, 0]
    assert set(doc["artifacts"]) >= {"sweep.csv", "sweep.jsonl", "sweep_points.csv", "sweep.png"}
    assert [r.experiment for r in find_runs(fake_sweep.parent)] == ["reorient-sweep"]


def test_the_figure_draws_each_values_success_rate_over_the_rows(fake_sweep) -> None:  # type: ignore[no-untyped-def]
    assert (fake_sweep / "sweep.png").stat().st_size > 10_000
    lines = [json.loads(s) for s in (fake_sweep / "sweep.jsonl").read_text().splitlines()]
    config = ReorientSweepConfig(
        params=(parse_param("rotation_speed_deg_s=2,5,10"), parse_param("angle_deg=2,4")),
        trials=4,
        seed=1,
    )
    title = ReorientSweepExperiment.title(config)
    fig = draw_sweep(sweep_figure(title, lines, config.params))
    assert "rotation_speed_deg_s x angle_deg" in fig.get_suptitle()
    speed_ax, angle_ax = fig.axes
    np.testing.assert_allclose(speed_ax.lines[0].get_xdata(), [2.0, 5.0, 10.0])
    # per speed, over both angles: 5 of 8, 3 of 8, 0 of 8 (read back from the table's rows)
    for ax, name in ((speed_ax, "rotation_speed_deg_s"), (angle_ax, "angle_deg")):
        values = sorted({r[name] for r in lines})
        rates = [np.mean([r["success"] for r in lines if r[name] == v]) for v in values]
        np.testing.assert_allclose(ax.lines[0].get_ydata(), rates)
    np.testing.assert_allclose(speed_ax.lines[0].get_ydata(), [5 / 8, 3 / 8, 0.0])
    summaries = point_summaries(config, lines)
    assert [s["successes"] for s in summaries] == [3, 2, 2, 1, 0, 0]
