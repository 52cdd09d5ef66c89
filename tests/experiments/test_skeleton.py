"""The experiment skeleton on toy experiments: status from criteria, partial results on an
exception and on Ctrl-C, the running document, the schema, the CLI's exit codes and options."""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import jsonschema
import pytest

from inhand.cli.main import main
from inhand.errors import ConfigError
from inhand.experiments import registry
from inhand.experiments.criteria import Criterion, at_least, at_most, is_true, within
from inhand.experiments.schema import RESULTS_SCHEMA, schema_text
from inhand.experiments.skeleton import Experiment, Outcome, RunContext, run_experiment

DOCS_SCHEMA = Path(__file__).resolve().parents[2] / "docs" / "results.schema.json"


@dataclass(frozen=True, kw_only=True)
class ToyConfig:
    seed: int = 0
    value: float = 1.0
    fail_at: int = -1  # step at which the run raises (-1: never)
    interrupt_at: int = -1  # step at which the run is "interrupted" (-1: never)
    axis: tuple[float, ...] = (1.0, 0.0, 0.0)


class Toy(Experiment[ToyConfig]):
    name = "toy"
    summary = "a toy experiment for the skeleton's tests"

    def __init__(self) -> None:
        self.seen_running: str = ""

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--value", type=float, default=1.0)
        p.add_argument("--fail-at", type=int, default=-1)
        p.add_argument("--interrupt-at", type=int, default=-1)
        p.add_argument("--axis", default="1,0,0")

    def config_from_args(self, args: argparse.Namespace) -> ToyConfig:
        return ToyConfig(
            seed=args.seed,
            value=args.value,
            fail_at=args.fail_at,
            interrupt_at=args.interrupt_at,
            axis=tuple(float(v) for v in args.axis.split(",")),
        )

    def default_config(self) -> ToyConfig:
        return ToyConfig()

    def run(self, config: ToyConfig, ctx: RunContext) -> Outcome:
        self.seen_running = json.loads((ctx.out_dir / "results.json").read_text())["status"]
        steps: list[float] = []
        outcome = Outcome(metrics={"steps_done": 0, "value": config.value}, data=steps)
        ctx.keep(outcome)
        update = ctx.progress(5, "step")
        for k in range(5):
            if k == config.fail_at:
                raise RuntimeError(f"toy failure at step {k}")
            if k == config.interrupt_at:
                raise KeyboardInterrupt
            steps.append(config.value * k)
            outcome.metrics = {"steps_done": k + 1, "value": config.value, "axis": config.axis}
            update(1)
        return outcome

    def criteria(self, config: ToyConfig, outcome: Outcome) -> list[Criterion]:
        return [at_most("value", outcome.metrics["value"], 2.0, "toy bar")]

    def plots(self, config: ToyConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        (out_dir / "steps.txt").write_text(" ".join(str(v) for v in outcome.data))
        return ["steps.txt"]


@pytest.fixture
def toy() -> Iterator[Toy]:
    exp = Toy()
    registry.register(exp)
    yield exp
    registry.unregister("toy")


def _doc(out: Path) -> dict:
    doc = json.loads((out / "results.json").read_text())
    jsonschema.validate(doc, RESULTS_SCHEMA)
    return doc


def test_a_run_that_meets_its_criteria_is_ok_and_valid(tmp_path: Path, toy: Toy) -> None:
    assert main(["run", "toy", "--out", str(tmp_path), "--value", "1.5"]) == 0
    assert toy.seen_running == "running"  # the config echo was on disk before the run began
    doc = _doc(tmp_path)
    assert (doc["status"], doc["failure_reason"]) == ("ok", "")
    assert doc["criteria"] == [
        {"name": "value", "value": 1.5, "bar": 2.0, "comparison": "<=", "passed": True,
         "description": "toy bar"}
    ]  # fmt: skip
    assert doc["metrics"]["steps_done"] == 5
    assert (tmp_path / "steps.txt").read_text() == "0.0 1.5 3.0 4.5 6.0"
    assert doc["artifacts"] == ["steps.txt"]


def test_a_missed_criterion_fails_the_run_naming_it(tmp_path: Path, toy: Toy, capsys) -> None:
    assert main(["run", "toy", "--out", str(tmp_path), "--value", "2.5"]) == 0
    doc = _doc(tmp_path)
    assert doc["status"] == "failed"
    assert doc["failure_reason"] == "criteria missed: value 2.5 (needs <= 2)"
    assert doc["criteria"][0]["passed"] is False
    assert "status: failed" in capsys.readouterr().out


def test_an_exception_writes_partial_results_and_error_log_and_exits_1(
    tmp_path: Path, toy: Toy, capsys
) -> None:
    assert main(["run", "toy", "--out", str(tmp_path), "--fail-at", "3"]) == 1
    doc = _doc(tmp_path)
    assert doc["status"] == "error"
    assert doc["failure_reason"] == "internal error: RuntimeError: toy failure at step 3"
    assert doc["metrics"]["steps_done"] == 3  # what the run had kept
    assert doc["criteria"] == []  # an unfinished run is not judged
    assert (tmp_path / "steps.txt").read_text() == "0.0 1.0 2.0"  # partial plots drawn
    assert "toy failure at step 3" in (tmp_path / "error.log").read_text()
    assert "error.log" in capsys.readouterr().err


def test_ctrl_c_writes_partial_results_and_exits_130(tmp_path: Path, toy: Toy) -> None:
    assert main(["run", "toy", "--out", str(tmp_path), "--interrupt-at", "2"]) == 130
    doc = _doc(tmp_path)
    assert doc["status"] == "interrupted"
    assert "Ctrl-C" in doc["failure_reason"]
    assert doc["metrics"]["steps_done"] == 2
    log = (tmp_path / "error.log").read_text()
    assert log.startswith("interrupted (Ctrl-C)") and "KeyboardInterrupt" in log


def test_a_clean_run_leaves_no_error_log_of_a_former_failed_one(tmp_path: Path, toy: Toy) -> None:
    assert main(["run", "toy", "--out", str(tmp_path), "--fail-at", "1"]) == 1
    assert (tmp_path / "error.log").exists()
    assert main(["run", "toy", "--out", str(tmp_path)]) == 0
    assert not (tmp_path / "error.log").exists()
    assert _doc(tmp_path)["status"] == "ok"


def test_a_plot_that_fails_never_loses_the_results(tmp_path: Path) -> None:
    class BadPlot(Toy):
        def plots(self, config: ToyConfig, outcome: Outcome, out_dir: Path) -> list[str]:
            raise ValueError("no axes")

    report = run_experiment(BadPlot(), ToyConfig(), tmp_path, echo=False)
    assert report.result.status == "ok"
    assert _doc(tmp_path)["metrics"]["steps_done"] == 5
    assert "while plotting" in (tmp_path / "error.log").read_text()


def test_an_output_path_that_is_a_file_is_bad_input(tmp_path: Path, toy: Toy, capsys) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["run", "toy", "--out", str(blocker)]) == 2
    assert "it is a file" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="seed must be an integer >= 0, got -1"):
        run_experiment(Toy(), ToyConfig(seed=-1), tmp_path / "x")


def test_negative_numbers_are_values_not_options(tmp_path: Path, toy: Toy) -> None:
    argv = ["run", "toy", "--out", str(tmp_path), "--axis", "-1,2.5,-3e-2", "--value", "-0.5"]
    assert main(argv) == 0
    doc = _doc(tmp_path)
    assert doc["config"]["axis"] == [-1.0, 2.5, -0.03]
    assert doc["config"]["value"] == -0.5
    assert main(["run", "toy", "--out", str(tmp_path), "--seed", "-3"]) == 2


def test_registering_a_name_twice_is_refused(toy: Toy) -> None:
    with pytest.raises(ConfigError, match="'toy' is registered twice"):
        registry.register(Toy())


def test_the_published_schema_is_the_code_schema() -> None:
    assert DOCS_SCHEMA.read_text() == schema_text()
    jsonschema.Draft202012Validator.check_schema(RESULTS_SCHEMA)


def test_the_schema_refuses_an_ok_run_with_a_failed_criterion(tmp_path: Path) -> None:
    report = run_experiment(Toy(), ToyConfig(value=3.0), tmp_path, echo=False)
    doc = report.result.to_dict()
    jsonschema.validate(doc, RESULTS_SCHEMA)
    doc["status"], doc["failure_reason"] = "ok", ""
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, RESULTS_SCHEMA)


@pytest.mark.parametrize(
    ("criterion", "passed"),
    [
        (at_most("a", 1.0, 1.0), True),
        (at_most("a", 1.0 + 1e-12, 1.0), False),
        (at_least("a", 0.9, 0.9), True),
        (at_least("a", float("nan"), 0.0), False),
        (at_least("a", None, 0.0), False),
        (within("a", 0.8, 0.8, 1.2), True),
        (within("a", 1.21, 0.8, 1.2), False),
        (is_true("a", True), True),
        (is_true("a", False), False),
        (is_true("a", None), False),
    ],
)
def test_criteria_compare_as_stated(criterion: Criterion, passed: bool) -> None:
    assert criterion.passed is passed
    assert criterion.to_dict()["passed"] is passed


def test_a_progress_bar_takes_an_estimate_and_a_corrected_total(tmp_path: Path) -> None:
    ctx = RunContext(tmp_path, show_progress=True)
    bar = ctx.progress(28.0, "sim s", estimate=17.0)
    assert bar.total == 17.0  # the expected duration, not the 28 s upper bound
    bar(10.0)
    bar.set_total(12.0)
    assert bar.total == 12.0
    bar(5.0)  # past the estimate: the total grows with it, never below what is done
    assert bar.total == 15.0
    bar.set_total(1.0)
    assert bar.total == 15.0
    assert ctx.progress(5.0, "step", estimate=9.0).total == 5.0  # never above the bound
    ctx.close()
