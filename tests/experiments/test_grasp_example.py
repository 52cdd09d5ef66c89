"""examples/grasp_with_registry.py runs as a user would run it, on a short hold, and its
results hold up: the Allegro from the registry still holds the cube with all four tips."""

from __future__ import annotations

import json
import runpy
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "grasp_with_registry.py"


def test_the_registry_example_grasps_and_reads_its_metrics(tmp_path, monkeypatch, capsys) -> None:
    out = tmp_path / "example"
    monkeypatch.setattr(sys, "argv", [str(EXAMPLE), "--hold", "0.3", "--out", str(out)])
    runpy.run_path(str(EXAMPLE), run_name="__main__")
    doc = json.loads((out / "results.json").read_text())
    assert doc["experiment"] == "hold-example" and doc["status"] == "ok", doc["failure_reason"]
    assert doc["config"] == {"robot": "allegro", "object_name": "cube_50", "hold_s": 0.3, "seed": 0}
    assert doc["metrics"]["fingers_touching"] == 4
    assert doc["metrics"]["object_motion_mm"] < 3.0  # measured 0.9 mm
    assert [c["passed"] for c in doc["criteria"]] == [True, True]
    assert "metrics read back: {'fingers_touching': 4" in capsys.readouterr().out
