"""Every run in its own folder: fresh timestamped folders, an earlier run's folder cleared (and
nothing else), foreign files refused by name, a busy folder refused, atomic writes, the manifest,
Ctrl-C marking the run, and ``inhand runs`` listing them."""

from __future__ import annotations

import json
import os
import re
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import jsonschema
import pytest

from inhand.cli.main import main
from inhand.errors import ConfigError
from inhand.experiments import manifest as manifest_mod
from inhand.experiments import registry
from inhand.experiments.criteria import Criterion, at_least
from inhand.experiments.results import write_atomic
from inhand.experiments.schema import RESULTS_SCHEMA
from inhand.experiments.skeleton import Experiment, Outcome, RunContext, run_experiment


@dataclass(frozen=True, kw_only=True)
class Cfg:
    seed: int = 0
    plot: bool = True
    interrupt: str = ""  # "run" or "plot": where a Ctrl-C arrives


class Mini(Experiment[Cfg]):
    name = "mini"
    summary = "a minimal experiment for the run-folder tests"
    metric_descriptions: ClassVar[Mapping[str, str]] = {"turn_deg": "how far it turned"}

    def config_from_args(self, args) -> Cfg:  # type: ignore[no-untyped-def]
        return Cfg(seed=args.seed)

    def default_config(self) -> Cfg:
        return Cfg()

    def run(self, config: Cfg, ctx: RunContext) -> Outcome:
        print("RUN BODY", flush=True)
        outcome = Outcome(
            metrics={
                "count": 4.0,
                "turn_deg": 35.4321,
                "axis": (0.7071067811865475, 0.7071067811865475, 0.0),
                "slip_at_s": None,
                "dropped": False,
            }
        )
        ctx.keep(outcome)
        if config.interrupt == "run":
            raise KeyboardInterrupt
        return outcome

    def criteria(self, config: Cfg, outcome: Outcome) -> list[Criterion]:
        return [at_least("turn_deg", outcome.metrics["turn_deg"], 28.0)]

    def plots(self, config: Cfg, outcome: Outcome, out_dir: Path) -> list[str]:
        if config.interrupt == "plot":
            raise KeyboardInterrupt
        if not config.plot:
            return []
        (out_dir / "plot.png").write_bytes(b"png")
        (out_dir / "sub").mkdir()
        (out_dir / "sub" / "frame.txt").write_text("f")
        return ["plot.png", "sub/frame.txt"]


def _doc(out: Path) -> dict:
    doc = json.loads((out / "results.json").read_text())
    jsonschema.validate(doc, RESULTS_SCHEMA)
    return doc


def test_default_folders_are_fresh_and_timestamped(tmp_path: Path) -> None:
    a = run_experiment(Mini(), Cfg(), None, out_root=tmp_path, echo=False).out_dir
    b = run_experiment(Mini(), Cfg(), None, out_root=tmp_path, echo=False).out_dir
    assert a != b and a.parent == b.parent == tmp_path / "mini"
    assert re.fullmatch(r"\d{8}-\d{6}", a.name)
    assert re.fullmatch(r"\d{8}-\d{6}(-\d+)?", b.name)
    assert _doc(a)["status"] == _doc(b)["status"] == "ok"


def test_an_earlier_run_is_cleared_with_a_line_and_nothing_of_it_survives(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "x35"
    run_experiment(Mini(), Cfg(), out, echo=False)
    assert (out / "plot.png").exists() and (out / "sub" / "frame.txt").exists()
    outside = tmp_path / "keep.txt"
    outside.write_text("mine")
    run_experiment(Mini(), Cfg(plot=False), out)
    assert f"{out} held an earlier run: cleared" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["results.json"]
    assert outside.read_text() == "mine"
    assert _doc(out)["manifest"]["files"] == ["results.json"]


def test_a_folder_with_foreign_files_is_refused_naming_them(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match=r"not an earlier run's outputs \(notes.txt\)"):
        run_experiment(Mini(), Cfg(), tmp_path, echo=False)
    run_dir = tmp_path / "run"
    run_experiment(Mini(), Cfg(), run_dir, echo=False)
    (run_dir / "thesis.tex").write_text("mine")
    with pytest.raises(ConfigError, match=r"thesis\.tex"):
        run_experiment(Mini(), Cfg(), run_dir, echo=False)
    assert (run_dir / "thesis.tex").read_text() == "mine"  # refused: nothing removed
    assert (run_dir / "plot.png").exists()


def test_a_killed_run_is_cleared_but_older_files_beside_it_are_not(tmp_path: Path) -> None:
    run_experiment(Mini(), Cfg(), tmp_path, echo=False)
    doc = json.loads((tmp_path / "results.json").read_text())
    doc["status"], doc["manifest"]["files"], doc["manifest"]["pid"] = "running", None, 999999999
    (tmp_path / "results.json").write_text(json.dumps(doc))
    old = tmp_path / "older.txt"
    old.write_text("mine")
    past = time.time() - 3600
    os.utime(old, (past, past))
    with pytest.raises(ConfigError, match=r"older\.txt"):
        run_experiment(Mini(), Cfg(), tmp_path, echo=False)
    old.unlink()
    run_experiment(Mini(), Cfg(plot=False), tmp_path, echo=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.json"]


def test_a_folder_a_live_run_writes_into_is_refused(tmp_path: Path) -> None:
    run_experiment(Mini(), Cfg(), tmp_path, echo=False)
    doc = json.loads((tmp_path / "results.json").read_text())
    doc["status"], doc["manifest"]["pid"] = "running", os.getppid()  # a live process, not us
    (tmp_path / "results.json").write_text(json.dumps(doc))
    with pytest.raises(ConfigError, match=f"in use by a run still going \\(pid {os.getppid()}\\)"):
        run_experiment(Mini(), Cfg(), tmp_path, echo=False)


def test_writes_are_atomic_and_leave_no_temporaries(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "results.json"
    write_atomic(path, "old")

    def broken(src: str, dst: str) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError, match="disk full"):
        write_atomic(path, "new")
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


def test_the_manifest_records_provenance(tmp_path: Path) -> None:
    registry.register(Mini())
    try:
        assert main(["run", "mini", "--out", str(tmp_path), "--seed", "3"]) == 0
    finally:
        registry.unregister("mini")
    m = _doc(tmp_path)["manifest"]
    assert m["command"] == ["inhand", "run", "mini", "--out", str(tmp_path), "--seed", "3"]
    assert m["inhand_version"] and m["started_at"] <= m["ended_at"]
    assert m["git_commit"] is None or re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", m["git_commit"])
    assert m["files"] == ["plot.png", "results.json", "sub"]


def test_no_git_gives_no_commit_and_no_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", "")
    manifest_mod.git_commit.cache_clear()
    try:
        assert manifest_mod.git_commit() is None
    finally:
        manifest_mod.git_commit.cache_clear()


@pytest.mark.parametrize("where", ["run", "plot"])
def test_ctrl_c_marks_the_run_and_says_one_line(
    where: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    class Stopped(Mini):
        def config_from_args(self, args) -> Cfg:  # type: ignore[no-untyped-def]
            return Cfg(interrupt=where)

    registry.register(Stopped())
    try:
        assert main(["run", "mini", "--out", str(tmp_path)]) == 130
    finally:
        registry.unregister("mini")
    doc = _doc(tmp_path)
    assert doc["status"] == "interrupted" and "Ctrl-C" in doc["failure_reason"]
    assert doc["manifest"]["ended_at"] is not None
    assert doc["metrics"]["count"] == 4  # what the run kept
    err = capsys.readouterr().err
    assert err == f"inhand: interrupted; partial results in {tmp_path}\n"


def test_the_header_comes_first_and_the_summary_has_no_python(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run_experiment(Mini(), Cfg(), tmp_path / "r")
    out = capsys.readouterr().out
    assert out.index("mini: seed 0") < out.index(f"output: {tmp_path / 'r'}") < out.index("RUN")
    summary = out[out.index("RUN") :]
    assert "None" not in summary and "False" not in summary and "0.7071067" not in summary
    rows: dict[str, str] = {}
    for line in summary.splitlines()[1:]:
        rows.setdefault(line.split()[0], line)  # the metrics table comes before the criteria
    assert rows["count"].split()[1] == "4"
    assert rows["axis"].split(None, 1)[1].startswith("(0.7071, 0.7071, 0)")
    assert rows["slip_at_s"].split()[1:] == ["-", "s"]
    assert rows["dropped"].split()[1] == "no"
    assert rows["turn_deg"].split()[1:] == ["35.43", "deg", "how", "far", "it", "turned"]


def test_runs_lists_past_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run_experiment(Mini(), Cfg(), None, out_root=tmp_path, echo=False)
    run_experiment(Mini(), Cfg(interrupt="run"), tmp_path / "stopped", echo=False)
    capsys.readouterr()
    assert main(["runs", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["folder", "experiment", "status", "started", "(UTC)", "headline"]
    body = sorted(lines[2:])
    assert len(body) == 2
    assert any("ok" in row.split() and "turn_deg 35.43 (met)" in row for row in body)
    assert any(row.startswith(str(tmp_path / "stopped")) and " interrupted " in row for row in body)
    assert main(["runs", str(tmp_path / "none")]) == 2


def test_a_folder_of_schema_1_is_cleared_by_its_artifacts(tmp_path: Path) -> None:
    old = {"schema_version": 1, "experiment": "reorient", "status": "ok", "artifacts": ["a.png"]}
    (tmp_path / "results.json").write_text(json.dumps(old))
    (tmp_path / "a.png").write_bytes(b"png")
    (tmp_path / ".results.json.tmp").write_text("{")
    run_experiment(Mini(), Cfg(plot=False), tmp_path, echo=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.json"]


def test_the_schema_requires_the_manifest(tmp_path: Path) -> None:
    doc = _doc(run_experiment(Mini(), Cfg(), tmp_path, echo=False).out_dir)
    assert doc["schema_version"] == 2
    del doc["manifest"]
    with pytest.raises(jsonschema.ValidationError, match="'manifest' is a required property"):
        jsonschema.validate(doc, RESULTS_SCHEMA)


@pytest.mark.parametrize(
    ("doc", "headline"),
    [
        (  # a failed run names the criterion it missed, not the first one it met
            {"status": "failed", "failure_reason": "goal missed: off-axis 13.4 deg > 10 deg",
             "criteria": [{"name": "achieved_fraction", "value": 1.02, "passed": True},
                          {"name": "off_axis_deg", "value": 13.36, "passed": False}]},
            "off_axis_deg 13.36 (missed)",
        ),
        (  # a procedure that failed with every criterion met: its reason, cut to one line
            {"status": "failed", "failure_reason": "the object left the hands at t = 2.575 s: "
             "its centre is 143 mm from hand 2's, beyond the 141 mm at which that hand can touch",
             "criteria": [{"name": "fused.position_rms_error_mm", "value": 0.04, "passed": True}]},
            "the object left the hands at t = 2.575 s: its centre is 1...",
        ),
        (
            {"status": "ok", "criteria": [{"name": "turn_deg", "value": 35.43, "passed": True}]},
            "turn_deg 35.43 (met)",
        ),
        ({"status": "ok", "metrics": {"label": "x", "count": 4}}, "count 4"),
    ],
)  # fmt: skip
def test_the_runs_headline_says_why_a_failed_run_failed(
    doc: dict[str, object], headline: str
) -> None:
    from inhand.cli.runs import _headline

    assert _headline(doc) == headline
