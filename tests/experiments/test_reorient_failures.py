"""An internal error inside a trial keeps what was recorded and still exits 1 from the CLI."""

import json

import pytest

import inhand.experiments.reorient.run as reorient_run
from inhand.cli.main import main
from inhand.control.circular_reorientation import CircularReorientation
from inhand.experiments.hand_world import HandWorldConfig
from inhand.experiments.handover import HandoverConfig
from inhand.experiments.reorient.config import ReorientExperimentConfig


class _Boom(CircularReorientation):
    def step(self, observation):  # type: ignore[no-untyped-def]
        raise RuntimeError("controller exploded")


def test_an_exception_in_the_rotation_keeps_the_rows_and_the_reason(monkeypatch):
    monkeypatch.setattr(reorient_run, "CircularReorientation", _Boom)
    outcome = reorient_run.run_trial(ReorientExperimentConfig(angle_deg=5))
    assert isinstance(outcome.error, RuntimeError)
    assert outcome.result.status == "failed"
    assert "internal error: RuntimeError: controller exploded" in outcome.result.failure_reason
    phases = set(outcome.recorder.strings("phase"))
    assert {"grasp", "settle"} <= phases  # the grasp that happened is kept


def test_the_cli_writes_what_it_had_then_exits_1(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(reorient_run, "CircularReorientation", _Boom)
    assert main(["run", "reorient", "--angle", "5", "--out", str(tmp_path)]) == 1
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["status"] == "error"
    assert data["failure_reason"] == "internal error: RuntimeError: controller exploded"
    assert data["metrics"] == {}  # it never finished a rotation: no figures to report
    assert (tmp_path / "trajectory.npz").exists()
    assert "RuntimeError" in (tmp_path / "error.log").read_text()
    assert "internal error" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda: HandWorldConfig(center_B=(0.08, 0.0, 0.02), opening_m=0.0), "opening_m"),
        (lambda: HandWorldConfig(force_rate_hz=0.0), "force_rate_hz"),
        (lambda: HandoverConfig(release_max_motion_m=0.0), "release_max_motion_m"),
        (lambda: ReorientExperimentConfig(tactile_rate_hz=-1.0), "tactile_rate_hz"),
        (lambda: ReorientExperimentConfig(world=HandWorldConfig()), "world.center_B"),
    ],
)
def test_experiment_config_rejects_bad_fields_naming_them(make, needle):
    with pytest.raises(ValueError, match=needle):
        make()
