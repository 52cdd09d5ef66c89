"""Trials in parallel give the serial run's rows; an interrupted pool leaves no worker behind."""

from __future__ import annotations

import importlib.util
import json
import math
import multiprocessing as mp
import time

import pytest

from inhand.errors import ConfigError
from inhand.experiments.parallel import InOrder, ParallelConfig, map_trials
from inhand.experiments.reorient.suite import ReorientSuiteExperiment, SuiteConfig
from inhand.experiments.skeleton import run_experiment

#: a short suite: 2 objects x 2 feedback modes, 2 deg each (a few seconds per run)
SHORT = {"trials": 2, "angle_deg": 2.0, "seed": 3}


def _suite(parallel: ParallelConfig, out) -> dict:  # type: ignore[no-untyped-def]
    config = SuiteConfig(**SHORT, parallel=parallel)  # type: ignore[arg-type]
    report = run_experiment(ReorientSuiteExperiment(), config, out, echo=False)
    # completed (no error): "ok" exactly when every criterion passed (2 deg trials miss some)
    met = all(c["passed"] for c in report.result.criteria)
    assert report.result.status == ("ok" if met else "failed"), report.result.failure_reason
    doc = json.loads((out / "trials.json").read_text())
    results = json.loads((out / "results.json").read_text())
    assert doc["metrics"]["workers"] == results["metrics"]["workers"] == parallel.workers
    assert doc["metrics"]["backend"] == parallel.backend
    assert doc["metrics"]["wall_time_s"] > 0.0
    return doc


@pytest.fixture(scope="module")
def serial(tmp_path_factory) -> dict:  # type: ignore[no-untyped-def]
    return _suite(ParallelConfig(workers=1), tmp_path_factory.mktemp("serial"))


def test_the_short_suite_has_rows_that_tell_trials_apart(serial) -> None:  # type: ignore[no-untyped-def]
    rows = serial["trials"]
    assert [(r["trial"], r["feedback"]) for r in rows] == [
        (0, "touch"),
        (0, "none"),
        (1, "touch"),
        (1, "none"),
    ]
    angles = [r["achieved_angle_deg"] for r in rows]
    assert all(math.isfinite(a) for a in angles)
    assert len(set(angles)) == len(angles)  # a mix-up of rows would show


def test_two_worker_processes_give_the_serial_rows_in_the_serial_order(serial, tmp_path) -> None:  # type: ignore[no-untyped-def]
    pooled = _suite(ParallelConfig(workers=2), tmp_path)
    assert pooled["trials"] == serial["trials"]


@pytest.mark.skipif(
    importlib.util.find_spec("ray") is None,
    reason="ray is not installed (the optional extra: pip install 'inhand[ray]')",
)
def test_ray_tasks_give_the_serial_rows(serial, tmp_path) -> None:  # type: ignore[no-untyped-def]
    on_ray = _suite(ParallelConfig(workers=2, backend="ray"), tmp_path)
    assert on_ray["trials"] == serial["trials"]


def test_results_are_handed_on_in_index_order_whatever_order_they_arrive() -> None:
    seen: list[tuple[int, str]] = []
    order: InOrder[str] = InOrder(4, lambda i, r: seen.append((i, r)))
    order.put(2, "c")
    order.put(1, "b")
    assert seen == []  # 0 is not back yet
    order.put(0, "a")
    assert seen == [(0, "a"), (1, "b"), (2, "c")]
    order.put(3, "d")
    assert order.results() == ["a", "b", "c", "d"]


def test_the_pool_returns_results_in_item_order() -> None:
    assert map_trials(abs, [-3, 2, -1, 0], ParallelConfig(workers=2)) == [3, 2, 1, 0]


def _new_children(before: set[int], wait_s: float = 5.0) -> list[object]:
    """Child processes started since ``before`` (pids) still alive after up to ``wait_s``
    (other tests' children do not count)."""
    deadline = time.monotonic() + wait_s
    while True:
        left = [p for p in mp.active_children() if p.pid not in before]
        if not left or time.monotonic() > deadline:
            return left
        time.sleep(0.05)


def test_an_interrupted_pool_leaves_no_worker_running() -> None:
    def interrupt() -> None:
        raise KeyboardInterrupt

    before = {p.pid for p in mp.active_children()}
    # the first item returns at once and the parent is interrupted while the second sleeps
    with pytest.raises(KeyboardInterrupt):
        map_trials(time.sleep, [0, 60], ParallelConfig(workers=2), on_done=interrupt)
    assert _new_children(before) == []


def test_a_failed_trial_stops_the_others_and_is_raised() -> None:
    before = {p.pid for p in mp.active_children()}
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="non-negative"):
        map_trials(time.sleep, [60, -1], ParallelConfig(workers=2))
    assert _new_children(before) == []
    assert time.monotonic() - t0 < 30.0  # the 60 s trial was stopped, not waited for


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"workers": 0}, "workers"),
        ({"workers": 2.0}, "workers"),
        ({"backend": "dask"}, "dask"),
        ({"ray_address": "10.0.0.1:6379"}, "ray backend"),
    ],
)
def test_bad_parallel_settings_are_named(kwargs, word) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ConfigError, match=word):
        ParallelConfig(**kwargs)
