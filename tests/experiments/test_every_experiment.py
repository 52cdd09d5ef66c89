"""Every registered experiment, benchmark and sweep, through the CLI on its short setting
(``--smoke``): it completes, its results.json validates against the published schema and
carries criteria."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from inhand.cli.main import main
from inhand.experiments.registry import BENCHMARKS, EXPERIMENTS, SWEEPS, load_builtin
from inhand.experiments.schema import RESULTS_SCHEMA

load_builtin()

ENTRIES = (
    [("run", n) for n in sorted(EXPERIMENTS)]
    + [("bench", n) for n in sorted(BENCHMARKS)]
    + [("sweep", n) for n in sorted(SWEEPS)]
)


@pytest.mark.parametrize(("command", "name"), ENTRIES, ids=[f"{c}:{n}" for c, n in ENTRIES])
def test_runs_short_and_writes_valid_results(command: str, name: str, tmp_path: Path) -> None:
    assert main([command, name, "--smoke", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "results.json").read_text())
    jsonschema.validate(doc, RESULTS_SCHEMA)
    assert doc["experiment"] == (SWEEPS[name].name if command == "sweep" else name)
    assert doc["kind"] == ("benchmark" if command == "bench" else "experiment")
    assert doc["metrics"], "no figures written"
    assert doc["criteria"], "every experiment states its criteria"
    # the status follows from the criteria and the procedure: never an error or interruption
    passed = all(c["passed"] for c in doc["criteria"])
    procedure_failed = doc["failure_reason"] and not doc["failure_reason"].startswith("criteria")
    assert doc["status"] == ("ok" if passed and not procedure_failed else "failed"), doc[
        "failure_reason"
    ]
    for artifact in doc["artifacts"]:
        assert (tmp_path / artifact).is_file(), artifact
    assert not (tmp_path / "error.log").exists()
