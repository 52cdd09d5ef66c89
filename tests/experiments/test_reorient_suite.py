"""reorient-suite's bookkeeping on stand-in trials: counts, rates, rows written as it goes."""

from __future__ import annotations

import csv
import json
from types import SimpleNamespace

import pytest

import inhand.experiments.reorient.suite as suite
from inhand.control.circular_reorientation import FeedbackMode
from inhand.experiments.reorient.suite import ReorientSuiteExperiment, SuiteConfig
from inhand.experiments.results import ExperimentResult, wilson_interval
from inhand.experiments.skeleton import run_experiment

#: per trial index: (success, grasp_settled, reached the rotation) for either mode
PLAN = {
    0: (True, True, True),
    1: (True, False, True),
    2: (False, True, True),
    3: (False, None, False),
}


def _fake_trial(cfg):  # type: ignore[no-untyped-def]
    i = cfg.seed % 1000
    ok, settled, rotated = PLAN[i]
    metrics = (
        {"success": ok, "achieved_angle_deg": 20.0 if ok else 10.0, "off_axis_deg": 1.0,
         "estimated_angle_deg": 20.0, "dropped": False, "broken": False,
         "force_rms_error_n": 0.4, "controller_status": "done", "grasp_settled": settled}
        if rotated
        else {}
    )  # fmt: skip
    result = ExperimentResult(
        experiment="reorient", status="ok" if ok else "failed",
        failure_reason="" if ok else ("goal missed" if rotated else "grasp unstable after release"),
        seed=cfg.seed, config=cfg, object={"shape": "box"}, metrics=metrics,
    )  # fmt: skip
    return SimpleNamespace(result=result)


def test_the_suite_counts_successes_unsettled_grasps_and_never_grasped_per_mode(
    monkeypatch, tmp_path
):
    monkeypatch.setattr(suite, "run_trial", _fake_trial)
    report = run_experiment(
        ReorientSuiteExperiment(), SuiteConfig(trials=4, angle_deg=20.0, seed=2), tmp_path
    )
    result = report.result
    for mode in (FeedbackMode.TOUCH, FeedbackMode.NONE):
        m = result.metrics[mode.value]
        assert (m["trials"], m["successes"]) == (4, 2)
        assert (m["wilson95_low"], m["wilson95_high"]) == pytest.approx(wilson_interval(2, 4))
        assert m["not_grasped"] == 1  # trial 3 never rotated
        assert m["released_unsettled"] == 1  # trial 1: let go at the limit, held
        assert m["dropped"] == 0
        assert m["median_achieved_fraction"] == pytest.approx(1.0)  # 20, 20, 10 of 20
    with (tmp_path / "trials.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 8 and {r["feedback"] for r in rows} == {"touch", "none"}
    assert [r["grasp_settled"] for r in rows[:8:2]] == ["True", "False", "True", ""]
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["experiment"] == "reorient-suite"
    # 2 of 4 with touch feedback: below the 80 % aim, so the suite's criterion fails
    assert doc["criteria"][0]["name"] == "touch_success_rate"
    assert doc["criteria"][0]["value"] == pytest.approx(0.5)
    assert (doc["status"], doc["criteria"][0]["passed"]) == ("failed", False)


def test_estimates_off_by_more_than_5_deg_are_counted_with_the_flags_that_caught_them() -> None:
    def row(
        est: float, achieved: float, flagged: bool, ok: bool, status: str = "done"
    ) -> dict[str, object]:
        return {
            "success": ok, "achieved_angle_deg": achieved, "estimated_angle_deg": est,
            "estimate_flagged": flagged, "dropped": False, "grasp_settled": True,
            "controller_status": status,
        }  # fmt: skip

    rows = [
        row(19.6, 12.8, True, False),  # off by 6.8, flagged
        row(18.1, 3.6, False, False),  # off by 14.5, missed
        row(20.0, 15.5, True, False),  # off by 4.5: not off, flagged
        row(19.5, 18.0, True, True),  # a success flagged
        row(19.0, 19.5, False, True),
        row(float("nan"), float("nan"), False, False),  # never rotated
        row(16.3, 10.7, False, False, "lost_contact"),  # off by 5.6, said by its status
        row(19.5, 4.0, False, False, "ok"),  # off, the time ran out: not said
    ]
    c = suite.mode_counts(rows, 20.0)
    assert (c["estimate_off"], c["estimate_off_flagged"], c["flagged_successes"]) == (4, 1, 1)
    assert c["estimate_off_said"] == 2
    # the modes' rows without the flag (a run before it existed) count as unflagged
    old = [{k: v for k, v in r.items() if k != "estimate_flagged"} for r in rows]
    assert suite.mode_counts(old, 20.0)["estimate_off_flagged"] == 0
