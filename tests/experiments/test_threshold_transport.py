"""The s4 trial with its plant in a second process over zenoh gives the one-process result
exactly: same metrics, same rows, bit for bit; the link's latency is reported."""

from __future__ import annotations

from inhand.experiments.threshold.config import ThresholdRunConfig
from inhand.experiments.threshold.experiment import run_configured_trial
from inhand.experiments.threshold.run import TrialSettings

SHORT = TrialSettings(lift_m=0.005, forward_m=0.0, twist_deg=4.0, hold_s=0.1)
TIMING = {"tick_p50_us", "tick_p99_us"}
LINK = {"messages", "message_latency_p50_us", "message_latency_p99_us"}
LINK |= {"request_round_trip_p50_us", "request_round_trip_p99_us"}


def test_paper_box_over_zenoh_matches_one_process() -> None:
    local_trial, local = run_configured_trial(
        ThresholdRunConfig(object_name="paper-box", settings=SHORT)
    )
    remote_trial, remote = run_configured_trial(
        ThresholdRunConfig(object_name="paper-box", settings=SHORT, transport="zenoh")
    )
    assert remote.keys() - local.keys() == LINK
    assert remote["transport"] == "zenoh" and remote["messages"] > 1000
    assert 0 < remote["message_latency_p50_us"] <= remote["message_latency_p99_us"]
    for key in local.keys() - TIMING - {"transport"}:
        assert local[key] == remote[key], key
    assert local["completed"] and not local["crushed"] and local["hardness_correct"]
    assert local_trial.failure == remote_trial.failure == ""
    a, b = local_trial.rows, remote_trial.rows
    assert len(a) == len(b) > 100
    for key in sorted(a.keys() - {"tick_wall_s"}):
        assert a.column(key).tobytes() == b.column(key).tobytes(), key
