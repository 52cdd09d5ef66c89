"""The tactile-probe experiment, short: results, plots, spreading beats binning, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from inhand.cli.main import main
from inhand.errors import ConfigError
from inhand.experiments.sensing.tactile_probe import TactileProbeConfig, run_tactile_probe


def test_short_sweep_writes_results_and_spreading_interpolates(tmp_path: Path) -> None:
    cfg = TactileProbeConfig(steps=4, settle_steps=80, seed=1)
    result = run_tactile_probe(cfg, tmp_path)
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["experiment"] == "tactile-probe" and doc["seed"] == 1
    m = doc["metrics"]
    assert m["ideal_force_sum_error_pct"] < 1e-6  # the image before noise sums to the solver
    assert m["solver_normal_force_mean_n"] == pytest.approx(1.0, rel=0.02)
    assert m["force_sum_error_pct"] < 10.0
    # steps at 0, 1.25, 2.5, 3.75, 5 mm: binning is off by up to half a taxel, the foam is not
    assert m["cog_max_error_mm_no_spreading"] > 1.0
    assert m["cog_rms_error_mm"] < 0.6 * m["cog_rms_error_mm_no_spreading"]
    for name in result.artifacts:
        assert (tmp_path / name).stat().st_size > 1000


def test_bad_inputs() -> None:
    with pytest.raises(ConfigError, match="steps"):
        TactileProbeConfig(steps=0)
    with pytest.raises(ConfigError, match="force_n"):
        TactileProbeConfig(force_n=50.0)


def test_cli_bad_force_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "tactile-probe", "--force", "-1", "--out", str(tmp_path)]) == 2
    assert "-1" in capsys.readouterr().err
