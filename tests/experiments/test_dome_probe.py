"""The dome-probe experiment: a short run, its criteria, its metrics on synthetic presses, the
CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from inhand.cli.main import main
from inhand.errors import ConfigError
from inhand.experiments.registry import get_experiment
from inhand.experiments.sensing.dome_probe import (
    DomeProbeConfig,
    DomeProbeExperiment,
    probe_metrics,
)
from inhand.experiments.skeleton import Outcome, run_experiment
from inhand.sensors.dome_layout import DomeLayout
from inhand.sensors.readings import OpticalDomeReading
from inhand.sim.dome_probe_rig import PressResult

LAYOUT = DomeLayout()


def test_short_run_meets_the_done_criteria(tmp_path: Path) -> None:
    config = DomeProbeConfig(
        elements=(0, 9, 30), normal_forces_n=(1.5,), shear_angles_deg=(0.0, 135.0), plots=False
    )
    run_experiment(DomeProbeExperiment(), config, tmp_path, echo=False)
    doc = json.loads((tmp_path / "results.json").read_text())
    m = doc["metrics"]
    assert doc["experiment"] == "dome-probe"
    assert m["probes"] == 6 and m["elements_probed"] == 3
    assert [d["element"] for d in m["per_element"]] == [0, 9, 30]
    assert m["normal_force_rms_error_pct"] <= 5.0
    assert m["normal_force_rms_error_pct"] == pytest.approx(
        100 * m["normal_force_rms_error_n"] / 3.0
    )
    assert m["shear_direction_rms_error_deg"] <= 10.0
    assert m["solver_vs_applied_max_n"] < 1e-3  # the probe settled: contact force = known force
    assert m["probed_element_share_min"] > 0.8  # a 2 mm probe loads mostly its element
    assert m["large_probe_elements_loaded"] >= 3  # a 10 mm probe spreads over several
    assert m["large_probe_total_over_max_element"] > 1.2
    assert doc["artifacts"] == []
    crit = {c["name"]: (c["value"], c["bar"], c["passed"]) for c in doc["criteria"]}
    assert crit == {
        "normal_force_rms_error_pct": (m["normal_force_rms_error_pct"], 5.0, True),
        "shear_direction_rms_error_deg": (m["shear_direction_rms_error_deg"], 10.0, True),
    }


def test_criteria_hold_the_done_bars() -> None:
    exp, cfg = DomeProbeExperiment(), DomeProbeConfig()

    def verdicts(normal_pct: float, shear_deg: float) -> list[bool]:
        m = {"normal_force_rms_error_pct": normal_pct, "shear_direction_rms_error_deg": shear_deg}
        return [c.passed for c in exp.criteria(cfg, Outcome(metrics=m))]

    assert verdicts(4.9, 9.9) == [True, True]
    assert verdicts(5.1, 9.9) == [False, True]
    assert verdicts(4.9, 10.1) == [True, False]


def test_a_run_writes_the_dome_pictures(tmp_path: Path) -> None:
    config = DomeProbeConfig(elements=(20,), normal_forces_n=(1.0,), shear_angles_deg=(45.0,))
    result = run_experiment(DomeProbeExperiment(), config, tmp_path, echo=False).result
    assert result.metrics["probes"] == 1
    assert sorted(result.artifacts) == sorted(
        [
            "dome_forces.png",
            "normal_error_map.png",
            "shear_direction_error_map.png",
            "dome_spread.png",
        ]
    )
    for name in result.artifacts:
        assert (tmp_path / name).stat().st_size > 10_000


def _press(k: int, F: np.ndarray, rec: np.ndarray) -> PressResult:
    f = np.zeros((41, 3))
    f[k] = rec
    fn = np.maximum(-(f * LAYOUT.n_S).sum(axis=1), 0.0)
    reading = OpticalDomeReading(
        t=0.0, element_force_S=f, normal_force_n=fn, shear_force_K=np.zeros((41, 2)),
        grey_value=fn, centroid_displacement=np.zeros((41, 2)),
    )  # fmt: skip
    ideal = np.zeros((41, 3))
    ideal[k] = F
    return PressResult(
        reading=reading, ideal_element_forces_S=ideal, solver_force_S=F,
        applied_force_S=F, probe_p_S=np.zeros(3),
    )  # fmt: skip


def test_metrics_measure_normal_and_shear_direction_errors() -> None:
    k = 10
    R = LAYOUT.R_SK[k]
    F = -1.0 * R[:, 2] + 0.3 * R[:, 0]
    a = math.radians(30.0)
    rotated = -1.1 * R[:, 2] + 0.3 * (math.cos(a) * R[:, 0] + math.sin(a) * R[:, 1])
    m = probe_metrics(LAYOUT, [(k, _press(k, F, F)), (k, _press(k, F, rotated))], 3.0)
    assert m["normal_force_rms_error_n"] == pytest.approx(math.sqrt(0.1**2 / 2))
    assert m["shear_direction_rms_error_deg"] == pytest.approx(math.sqrt(30.0**2 / 2))
    assert m["shear_direction_max_error_deg"] == pytest.approx(30.0)
    assert m["normal_force_bias_n"] == pytest.approx(0.05)


def test_cli_refuses_bad_input_with_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["run", "dome-probe", "--elements", "41", "--out", str(tmp_path)]) == 2
    assert "41" in capsys.readouterr().err
    assert main(["run", "dome-probe", "--normal", "0.5,x", "--out", str(tmp_path)]) == 2
    assert main(["run", "dome-probe", "--shear-ratio", "2", "--out", str(tmp_path)]) == 2
    with pytest.raises(ConfigError):
        DomeProbeConfig(normal_forces_n=(5.0,))


def test_registered() -> None:
    entry = get_experiment("dome-probe")
    assert isinstance(entry.default_config(), DomeProbeConfig)
