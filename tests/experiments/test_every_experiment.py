"""Every registered experiment, benchmark and sweep, through the CLI on its short setting
(``--smoke``): it completes, its results.json validates against the published schema and
carries criteria, and every metric it describes is one it wrote."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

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


#: Experiments whose summary explains what their metrics mean (the meaning column).
DESCRIBED = (
    "reorient", "grasp", "haptic-dual", "haptic-rolling", "visuotactile", "rigidity-cup",
    "rigidity-egg", "rigidity-yarn", "threshold", "pose-filter", "tactile-probe", "dome-probe",
    "ft-calibration",
)  # fmt: skip


def written_names(metrics: Mapping[str, Any]) -> set[str]:
    """The metrics' names as a description may name them: top level, and for a group (a dict)
    ``group.name`` and its inner ``name`` (a per-estimate table's row)."""
    names = set(metrics)
    for key, value in metrics.items():
        if isinstance(value, Mapping):
            names |= {f"{key}.{inner}" for inner in value} | set(value)
    return names


@pytest.mark.parametrize("name", DESCRIBED)
def test_each_experiment_describes_its_metrics_in_one_short_line(name: str) -> None:
    meanings = EXPERIMENTS[name].metric_descriptions
    assert len(meanings) >= 3, name
    for key, text in meanings.items():
        assert text and "\n" not in text and len(text) <= 80, (key, text)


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
    entry = {"run": EXPERIMENTS, "bench": BENCHMARKS, "sweep": SWEEPS}[command][name]
    described = set(entry.metric_descriptions) - written_names(doc["metrics"])
    assert not described, f"described but not written: {sorted(described)}"
    for artifact in doc["artifacts"]:
        assert (tmp_path / artifact).is_file(), artifact
    assert not (tmp_path / "error.log").exists()
