"""``--viewer`` on a real run: without a display one line says so and the run's metrics are
those of a run without it; with a (fake) display the viewer is shown the run's own plant, which
it watches step to the end, and the metrics are again unchanged."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import pytest

from inhand.cli.main import main
from inhand.experiments.grasp.experiment import GraspExperiment
from inhand.experiments.skeleton import run_experiment
from inhand.models.scene import OBJECT_BODY
from inhand.viz.viewer import LiveViewer

WALL_CLOCK = {"wall_time_s"}  # the only metric a viewer may change (it throttles to real time)


def _metrics(folder: Path) -> dict[str, object]:
    doc = json.loads((folder / "results.json").read_text())
    assert doc["status"] == "ok", doc["failure_reason"]
    return {k: v for k, v in doc["metrics"].items() if k not in WALL_CLOCK}


def test_without_a_display_the_run_says_so_in_one_line_and_its_metrics_do_not_change(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", "grasp", "--smoke", "--out", str(tmp_path / "plain")]) == 0
    capsys.readouterr()
    assert main(["run", "grasp", "--smoke", "--viewer", "--out", str(tmp_path / "viewed")]) == 0
    captured = capsys.readouterr()
    said = [line for line in captured.out.splitlines() if line.startswith("viewer:")]
    assert said == [
        "viewer: no display (neither DISPLAY nor WAYLAND_DISPLAY is set); the run goes on "
        "without it"
    ]
    assert "Traceback" not in captured.out + captured.err
    assert _metrics(tmp_path / "viewed") == _metrics(tmp_path / "plain")
    doc = json.loads((tmp_path / "viewed" / "results.json").read_text())
    assert "--viewer" in doc["manifest"]["command"]


class FakeWindow:
    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        self.synced_t: list[float] = []
        self.closed = False

    def sync(self) -> None:
        self.synced_t.append(float(self.data.time))

    def is_running(self) -> bool:
        return True

    def close(self) -> None:
        self.closed = True


def test_the_viewer_is_given_the_model_and_data_of_the_plant_the_run_steps(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    windows: list[FakeWindow] = []

    def launch(model: mujoco.MjModel, data: mujoco.MjData) -> FakeWindow:
        windows.append(FakeWindow(model, data))
        return windows[-1]

    viewer = LiveViewer(launch=launch, environ={"DISPLAY": ":0"}, realtime=False)
    exp = GraspExperiment()
    run_experiment(exp, exp.fast_config(), tmp_path / "plain", echo=False)
    run_experiment(exp, exp.fast_config(), tmp_path / "viewed", viewer=viewer)
    assert "viewer:" not in capsys.readouterr().out
    assert len(windows) == 1
    window = windows[0]
    metrics = _metrics(tmp_path / "viewed")
    assert metrics == _metrics(tmp_path / "plain")
    # the data shown is the one the run stepped: its clock ended where the run's did, and the
    # window followed it there (synced while it ran, then closed with the run)
    # (sim_time_s is the last recorded tick's time; one control tick of 10 ms followed it)
    assert 0 <= window.data.time - float(metrics["sim_time_s"]) <= 0.01 + 1e-9
    assert window.synced_t[0] == 0.0 and window.synced_t[-1] > 0.5 * window.data.time
    assert len(window.synced_t) > 10 and window.closed
    # and it is the run's scene: the Allegro hand's actuators and the object body
    assert window.model.nu == 16 and window.model.body(OBJECT_BODY).id > 0
