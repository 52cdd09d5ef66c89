"""``inhand up threshold`` on an in-process bus: the four nodes run s4 to its end; a sensor
controller that dies mid-grasp stops the fingers (STOP) within the stated limit, with a line
that names the stale stream."""

from __future__ import annotations

import json
import logging
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from inhand.cli.main import main
from inhand.experiments.threshold.config import ThresholdRunConfig
from inhand.experiments.threshold.nodes import NODE_NAMES, FingerNode, UpTimings
from inhand.experiments.threshold.plant_node import PlantNode
from inhand.experiments.threshold.run import TrialSettings
from inhand.experiments.threshold.up import UpOptions, make_node, run_up
from inhand.runtime.streams import InprocBus

SHORT = TrialSettings(lift_m=0.005, forward_m=0.005, twist_deg=4.0, hold_s=0.1)
SLACK_S = 0.5
"""Detection may take this much longer than its stated limit on a loaded 2-core machine."""
TOLERANT = UpTimings(joints_stale_s=0.5, pins_stale_s=0.5, command_stale_s=0.5, peer_timeout_s=1.0)
"""Limits for the full run: threads of one process share the interpreter on a loaded machine."""


def test_the_four_nodes_grasp_lift_and_twist_the_paper_box(tmp_path: Path) -> None:
    config = ThresholdRunConfig(object_name="paper-box", settings=SHORT)
    options = UpOptions(
        bus="inproc", duration_s=15.0, out=tmp_path, timings=TOLERANT, wall_limit_s=90.0
    )
    summary = run_up(config, options)
    assert summary["ended"] == "done"
    assert summary["completed"] and not summary["crushed"] and not summary["dropped"]
    assert summary["hardness"] == "soft" and summary["hardness_correct"]
    assert 0.3 < summary["peak_force_n"] < summary["crush_force_n"]
    assert json.loads((tmp_path / "up_summary.json").read_text()) == summary


def test_a_dead_sensor_controller_stops_the_fingers(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    caplog.set_level(logging.INFO, logger="inhand.runtime")
    timings = UpTimings()
    config = ThresholdRunConfig(object_name="paper-box", settings=SHORT)
    options = UpOptions(
        bus="inproc", duration_s=15.0, out=tmp_path, timings=timings, wall_limit_s=90.0
    )
    bus, finished = InprocBus(), threading.Event()
    nodes = {n: make_node(n, config, bus, options, finished) for n in NODE_NAMES}
    running = {n: node.start() for n, node in nodes.items()}
    finger = nodes["finger"]
    plant = nodes["plant"]
    assert isinstance(finger, FingerNode) and isinstance(plant, PlantNode)
    try:
        deadline = time.monotonic() + 20.0
        while finger.sequencer.phase != "probe" and time.monotonic() < deadline:
            time.sleep(0.01)
        assert finger.sequencer.phase == "probe", "the fingers never touched"
        thread, stop = running.pop("sensor")
        stop.set()
        thread.join(2.0)
        killed = time.monotonic()
        while not finger.held and time.monotonic() - killed < timings.pins_stale_s + SLACK_S:
            time.sleep(0.005)
        detected = time.monotonic() - killed
        assert finger.held, "the finger node did not STOP"
        assert detected < timings.pins_stale_s + timings.controller_period_s + SLACK_S
        held_at = time.monotonic()  # safe_hold runs just after the fault is set: let it finish
        while np.any(finger._rates != 0.0) and time.monotonic() - held_at < SLACK_S:
            time.sleep(0.005)
        assert np.all(finger._rates == 0.0)
        time.sleep(0.3)  # the plant and the arm hold too once the finger's state goes stale
        assert plant.held and nodes["arm"].held
        kin = finger.kin
        q0 = plant.plant.read().joints.q.copy()
        time.sleep(0.3)
        q1 = plant.plant.read().joints.q.copy()
        for f in ("f1", "f2"):  # held still: the fingertips move less than 0.05 mm
            assert float(np.linalg.norm(kin.tip_B(f, q1) - kin.tip_B(f, q0))) < 5e-5
        lines = [r.getMessage() for r in caplog.records if "STOP" in r.getMessage()]
        assert any("finger: stream pins/f" in s and "stale" in s for s in lines), lines
    finally:
        for _, stop in running.values():
            stop.set()
        for thread, _ in running.values():
            thread.join(5.0)
        bus.close()


def _up(*extra: str) -> int:
    return main(["up", "threshold", "--bus", "inproc", "--duration", "1", *extra])


def test_up_runs_into_a_fresh_folder_with_a_manifest_and_inhand_runs_lists_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    assert _up() == 0  # completed and judged: the 1 s limit ends it before the motion
    assert _up("--seed", "1") == 0
    folders = sorted((tmp_path / "out" / "up-threshold").iterdir())
    assert len(folders) == 2, folders
    for folder, seed in zip(folders, ("0", "1"), strict=True):
        doc = json.loads((folder / "results.json").read_text())
        assert doc["experiment"] == "up-threshold" and doc["seed"] == int(seed)
        assert doc["manifest"]["command"][:3] == ["inhand", "up", "threshold"]
        assert doc["manifest"]["ended_at"] and "up_summary.json" in doc["manifest"]["files"]
        assert doc["artifacts"] == ["up_summary.json"]
        summary = json.loads((folder / "up_summary.json").read_text())
        assert doc["metrics"]["t_s"] == summary["t_s"] and 1.0 <= summary["t_s"] < 1.1
        assert doc["metrics"]["ended"] == "time limit 1 s" and doc["status"] == "failed"
        assert doc["failure_reason"] == "the run ended: time limit 1 s"
        assert doc["config"]["bus"] == "inproc" and doc["config"]["duration_s"] == 1.0
    out = capsys.readouterr().out
    assert f"output: {folders[0].relative_to(tmp_path)}" in out
    assert main(["runs"]) == 0
    listed = capsys.readouterr().out
    for folder in folders:
        assert str(folder.relative_to(tmp_path)) in listed
    assert listed.count("up-threshold  failed") == 2


def test_up_out_must_be_new_empty_or_an_earlier_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    assert _up("--out", str(mine)) == 2
    assert "notes.txt" in capsys.readouterr().err
    assert (mine / "notes.txt").read_text() == "keep me"
    earlier = tmp_path / "earlier"
    assert _up("--out", str(earlier)) == 0
    first = json.loads((earlier / "results.json").read_text())["manifest"]["started_at"]
    capsys.readouterr()
    assert _up("--out", str(earlier)) == 0
    assert f"{earlier} held an earlier run: cleared" in capsys.readouterr().out
    doc = json.loads((earlier / "results.json").read_text())
    assert doc["manifest"]["started_at"] >= first and sorted(p.name for p in earlier.iterdir()) == [
        "results.json",
        "up_summary.json",
    ]
    assert main(["up", "threshold", "--bus", "inproc", "--duration", "-1"]) == 2
    assert "-1" in capsys.readouterr().err
