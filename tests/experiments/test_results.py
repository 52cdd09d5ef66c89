import json

import numpy as np
import pytest

from inhand.control.circular_reorientation import FeedbackMode
from inhand.errors import ConfigError
from inhand.experiments.results import (
    ExperimentResult,
    ensure_out_dir,
    to_jsonable,
    wilson_interval,
)


def test_wilson_interval_known_values():
    # 8/10 -> [0.490, 0.943] (Wilson 1927; standard tables)
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-3)
    assert hi == pytest.approx(0.9433, abs=1e-3)
    assert wilson_interval(0, 30)[0] == 0.0
    assert wilson_interval(30, 30)[1] == pytest.approx(1.0)


def test_jsonable_handles_numpy_enum_nan():
    out = to_jsonable(
        {"a": np.arange(3), "m": FeedbackMode.TOUCH, "x": float("nan"), "b": np.bool_(True)}
    )
    assert out == {"a": [0, 1, 2], "m": "touch", "x": None, "b": True}


def test_result_file_has_required_keys(tmp_path):
    r = ExperimentResult(experiment="e", status="ok", failure_reason="", seed=3, config={"k": 1})
    data = json.loads(r.write(tmp_path).read_text())
    assert {
        "experiment",
        "status",
        "failure_reason",
        "seed",
        "config",
        "object",
        "versions",
        "metrics",
    } <= set(data)
    assert data["versions"]["mujoco"].startswith("4.0")


def test_unwritable_out_dir_is_a_config_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ConfigError, match="not writable"):
        ensure_out_dir(blocker / "sub")
