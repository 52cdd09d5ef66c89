import numpy as np
import pytest

from inhand.sim.recorder import Recorder


def test_columns_fill_missing_rows_with_nan(tmp_path):
    rec = Recorder()
    rec.record({"t": 0.0, "p": np.array([1.0, 2.0])})
    rec.record({"t": 0.1, "phase": "rotate"})
    np.testing.assert_allclose(rec.column("t"), [0.0, 0.1])
    p = rec.column("p")
    assert p.shape == (2, 2) and np.isnan(p[1]).all()
    assert rec.strings("phase") == ["", "rotate"]
    with pytest.raises(KeyError, match="recorded keys"):
        rec.column("missing")
    rec.save_npz(tmp_path / "r.npz")
    data = np.load(tmp_path / "r.npz")
    assert list(data["phase"]) == ["", "rotate"]


def test_rows_are_copied():
    rec = Recorder()
    a = np.zeros(2)
    rec.record({"a": a})
    a[:] = 5
    np.testing.assert_allclose(rec.column("a"), [[0.0, 0.0]])
