"""The tactile-probe experiment, short: results, criteria, plots, spreading beats binning, partial
results, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from inhand.cli.main import main
from inhand.errors import ConfigError
from inhand.experiments.sensing import tactile_probe
from inhand.experiments.sensing.tactile_probe import (
    COG_DONE_MM,
    FORCE_DONE_PCT,
    TactileProbeConfig,
    TactileProbeExperiment,
)
from inhand.experiments.skeleton import Outcome, run_experiment


def test_short_sweep_writes_results_and_spreading_interpolates(tmp_path: Path) -> None:
    cfg = TactileProbeConfig(steps=4, settle_steps=80, seed=1)
    report = run_experiment(TactileProbeExperiment(), cfg, tmp_path, echo=False)
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["experiment"] == "tactile-probe" and doc["seed"] == 1
    m = doc["metrics"]
    assert m["ideal_force_sum_error_pct"] < 1e-6  # the image before noise sums to the solver
    assert m["solver_normal_force_mean_n"] == pytest.approx(1.0, rel=0.02)
    assert m["force_sum_error_pct"] < 10.0
    assert m["probe_step_mm"] == pytest.approx(1.25)
    # steps at 0, 1.25, 2.5, 3.75, 5 mm: binning is off by up to half a taxel, the foam is not
    assert m["cog_max_error_mm_no_spreading"] > 1.0
    assert m["cog_rms_error_mm"] < 0.6 * m["cog_rms_error_mm_no_spreading"]
    crit = {c["name"]: c for c in doc["criteria"]}
    assert crit["cog_rms_error_mm"]["value"] == m["cog_rms_error_mm"]
    assert crit["cog_rms_error_mm"]["bar"] == COG_DONE_MM
    assert crit["force_sum_error_pct"]["value"] == m["force_sum_error_pct"]
    assert crit["force_sum_error_pct"]["bar"] == FORCE_DONE_PCT
    assert sorted(report.result.artifacts) == [
        "probe_errors.png",
        "probe_positions.png",
        "tactile_heatmaps.png",
    ]
    for name in report.result.artifacts:
        assert (tmp_path / name).stat().st_size > 1000


def test_criteria_hold_the_done_bars() -> None:
    exp, cfg = TactileProbeExperiment(), TactileProbeConfig()
    ok = exp.criteria(cfg, Outcome(metrics={"cog_rms_error_mm": 0.49, "force_sum_error_pct": 4.9}))
    assert [c.passed for c in ok] == [True, True]
    bad = exp.criteria(cfg, Outcome(metrics={"cog_rms_error_mm": 0.51, "force_sum_error_pct": 5.1}))
    assert [c.passed for c in bad] == [False, False]
    assert [c.passed for c in exp.criteria(cfg, Outcome())] == [False, False]  # not measured


def test_an_error_mid_sweep_keeps_how_far_it_got(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = {"n": 0}
    real = tactile_probe.estimate_contact_blob

    def failing(*args, **kwargs):  # two variants per step: the fifth call is step 2
        calls["n"] += 1
        if calls["n"] == 5:
            raise RuntimeError("blob estimator broke")
        return real(*args, **kwargs)

    monkeypatch.setattr(tactile_probe, "estimate_contact_blob", failing)
    cfg = TactileProbeConfig(steps=4, settle_steps=20)
    report = run_experiment(TactileProbeExperiment(), cfg, tmp_path, echo=False)
    doc = json.loads((tmp_path / "results.json").read_text())
    assert report.result.status == doc["status"] == "error"
    assert doc["metrics"] == {"steps_done": 2, "steps": 5}
    assert "blob estimator broke" in (tmp_path / "error.log").read_text()


def test_bad_inputs() -> None:
    with pytest.raises(ConfigError, match="steps"):
        TactileProbeConfig(steps=0)
    with pytest.raises(ConfigError, match="force_n"):
        TactileProbeConfig(force_n=50.0)


def test_cli_bad_force_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "tactile-probe", "--force", "-1", "--out", str(tmp_path)]) == 2
    assert "-1" in capsys.readouterr().err
