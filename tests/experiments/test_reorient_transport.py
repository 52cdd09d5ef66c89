"""The s1 trial with its plant over a transport: the paper's x case in a plant process over zenoh
gives the local run's result exactly; the CLI's ``--transport`` writes the link's latency."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from inhand.cli.main import main
from inhand.control.circular_reorientation import FeedbackMode
from inhand.experiments.registry import get_experiment
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.paper import PaperConfig
from inhand.experiments.reorient.run import TrialOutcome, run_trial
from inhand.sim.recorder import Recorder

LINK_KEYS = {
    "transport",
    "messages",
    "message_latency_p50_us",
    "message_latency_p99_us",
    "request_round_trip_p50_us",
    "request_round_trip_p99_us",
}


def _same_rows(a: Recorder, b: Recorder) -> None:
    assert len(a) == len(b) > 0 and a.keys() == b.keys()
    for key in sorted(a.keys()):
        try:
            column = a.column(key)
        except ValueError:  # a string column (phase, status)
            assert a.strings(key) == b.strings(key), key
            continue
        assert column.tobytes() == b.column(key).tobytes(), key


def _is_nan(v: object) -> bool:
    """A NaN metric (a figure the run could not give) equals a NaN one."""
    return isinstance(v, float) and math.isnan(v)


def _same_result(local: TrialOutcome, remote: TrialOutcome, transport: str) -> None:
    lm, rm = dict(local.result.metrics), dict(remote.result.metrics)
    assert rm.keys() - lm.keys() == LINK_KEYS and rm["transport"] == transport
    for key in lm.keys() - {"wall_time_s"}:
        same = lm[key] == rm[key] or (_is_nan(lm[key]) and _is_nan(rm[key]))
        assert same, (key, lm[key], rm[key])
    assert (local.result.status, local.result.failure_reason) == (
        remote.result.status,
        remote.result.failure_reason,
    )
    assert local.error is None and remote.error is None
    _same_rows(local.recorder, remote.recorder)


def test_the_paper_x_case_in_a_zenoh_plant_process_matches_the_local_run() -> None:
    config = PaperConfig().trial("x", FeedbackMode.TOUCH)  # what reorient-paper runs for x
    assert config.transport == "local" and config.angle_deg == 35.0
    local = run_trial(config)
    remote = run_trial(dataclasses.replace(config, transport="zenoh"))
    _same_result(local, remote, "zenoh")
    m = local.result.metrics
    assert m["achieved_angle_deg"] > 20.0 and m["rotation_time_s"] > 5.0  # a real rotation
    link = remote.result.metrics
    assert link["messages"] > 3 * len(remote.recorder) - 10
    assert 0 < link["message_latency_p50_us"] <= link["message_latency_p99_us"]


def test_a_short_trial_behind_an_in_process_server_matches_the_local_run() -> None:
    config = ReorientExperimentConfig(angle_deg=3.0, rotation_time_limit_s=1.0)
    local = run_trial(config)
    _same_result(local, run_trial(dataclasses.replace(config, transport="inproc")), "inproc")


def test_the_cli_over_zenoh_writes_the_message_latency(tmp_path: Path) -> None:
    argv = ["run", "reorient", "--angle", "3", "--transport", "zenoh", "--out", str(tmp_path)]
    assert main(argv) == 0
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["config"]["transport"] == "zenoh"
    m = doc["metrics"]
    assert m.keys() >= LINK_KEYS and m["transport"] == "zenoh"
    ticks = len(np.load(tmp_path / "trajectory.npz")["t"])
    assert m["messages"] > 3 * ticks - 10  # read, write, step per tick
    p50, p99 = m["message_latency_p50_us"], m["message_latency_p99_us"]
    assert math.isfinite(p99) and 0 < p50 <= p99
    assert p50 < m["request_round_trip_p50_us"]  # the plant's work is not latency


def test_the_cli_without_a_transport_writes_no_link_metrics(tmp_path: Path) -> None:
    assert main(["run", "reorient", "--smoke", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["config"]["transport"] == "local" and not LINK_KEYS & doc["metrics"].keys()


@pytest.mark.parametrize("name", ["reorient", "reorient-paper", "reorient-suite"])
def test_a_bad_transport_exits_2_naming_it_and_the_choices(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", name, "--transport", "pigeon", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "'pigeon'" in err and "local, inproc, zenoh" in err


def test_video_over_zenoh_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["run", "reorient", "--video", "--transport", "zenoh", "--out", str(tmp_path)]
    assert main(argv) == 2
    assert "video" in capsys.readouterr().err


def test_reorient_paper_cases_and_transport_reach_each_trial() -> None:
    entry = get_experiment("reorient-paper")
    p = argparse.ArgumentParser()
    p.add_argument("--seed", type=int, default=0)
    entry.add_arguments(p)
    config = entry.config_from_args(p.parse_args(["--cases", "x", "--transport", "inproc"]))
    assert config.cases == ("x",)
    trial = config.trial("x", FeedbackMode.TOUCH)
    assert trial.transport == "inproc" and trial.axis_W == (1.0, 0.0, 0.0)
