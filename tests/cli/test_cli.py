"""The CLI as a user drives it: listing, bad inputs (exit 2 with a message naming the value)."""

import argparse

import pytest

from inhand.cli.main import main
from inhand.experiments.registry import get_experiment
from inhand.models.registry import ROBOTS


def test_list_shows_experiments_robots_and_objects(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for word in ("reorient", "reorient-suite", "reorient-paper", "allegro", "cube_50", "egg"):
        assert word in out


def test_list_robots_section_is_the_registry_with_summaries_and_dof(capsys):
    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    start = lines.index("robots:")
    section = []
    for line in lines[start + 1 :]:
        if not line.startswith("  "):
            break
        section.append(line.split(maxsplit=3))
    assert [row[0] for row in section] == sorted(ROBOTS)
    for name, dof, unit, summary in section:
        assert (int(dof), unit, summary) == (ROBOTS[name].dof, "DOF", ROBOTS[name].summary)
    assert {"allegro": 16, "planar-dual-arm": 4}.items() <= {
        r[0]: int(r[1]) for r in section
    }.items()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["run", "reorient", "--axis", "0,0,0"], "0,0,0"),
        (["run", "reorient", "--axis", "nan,0,1"], "nan,0,1"),
        (["run", "reorient", "--axis", "w"], "'w'"),
        (["run", "reorient", "--object", "teapot"], "teapot"),
        (["run", "reorient", "--angle", "0"], "angle 0"),
        (["run", "reorient", "--angle", "200"], "angle 200"),
        (["run", "reorient", "--angle", "nan"], "angle nan"),
        (["run", "reorient", "--point", "1,2"], "1,2"),
        (["run", "nosuch"], "nosuch"),
        (["run", "reorient-suite", "--trials", "0"], "trials"),
        (["run", "reorient-paper", "--object", "teapot"], "teapot"),
    ],
)
def test_bad_input_exits_2_naming_the_value(argv, needle, capsys, tmp_path):
    assert main([*argv, "--out", str(tmp_path)] if argv[1] != "nosuch" else argv) == 2
    err = capsys.readouterr().err
    assert needle in err


def test_unwritable_out_dir_exits_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["run", "reorient", "--out", str(blocker / "x")]) == 2
    assert "not writable" in capsys.readouterr().err


def test_unknown_option_exits_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", "reorient", "--frobnicate"])
    assert exc.value.code == 2
    assert "frobnicate" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["reorient", "reorient-paper", "reorient-suite"])
def test_bad_fingertip_sensor_exits_2_naming_it_and_the_choices(name, capsys, tmp_path):
    argv = ["run", name, "--fingertip-sensor", "optical", "--out", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "'optical'" in err and "force" in err and "tactile" in err


def test_fingertip_sensor_option_reaches_each_config():

    for name in ("reorient", "reorient-paper", "reorient-suite"):
        entry = get_experiment(name)
        parser = argparse.ArgumentParser()
        parser.add_argument("--seed", type=int, default=0)
        entry.add_arguments(parser)
        assert entry.config_from_args(parser.parse_args([])).fingertip_sensor == "force"
        args = parser.parse_args(["--fingertip-sensor", "tactile"])
        assert entry.config_from_args(args).fingertip_sensor == "tactile", name


def test_list_shows_every_registered_controller_and_benchmark(capsys):
    from inhand.control.registry import CONTROLLERS
    from inhand.experiments.registry import BENCHMARKS

    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    controllers = lines[lines.index("controllers:") + 1 : lines.index("sensors:")]
    assert [line.split()[0] for line in controllers] == sorted(CONTROLLERS)
    benches = lines[lines.index("benchmarks (inhand bench NAME):") + 1 : lines.index("robots:")]
    assert [line.split()[0] for line in benches] == sorted(BENCHMARKS)


@pytest.mark.parametrize(("argv", "word"), [(["run", "--help"], "reorient"), (["run"], "grasp")])
def test_run_help_exits_0_listing_the_experiments(argv, word, capsys):
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: inhand run NAME") and f"\n  {word} " in out


def test_bench_help_exits_0_listing_the_benchmarks(capsys):
    assert main(["bench", "-h"]) == 0
    assert "\n  reorient " in capsys.readouterr().out


def test_an_experiments_help_shows_its_defaults(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["run", "reorient", "--help"])
    assert stop.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    for shown in ("(default: 0)", "(default: 35.0)", "(default: cube_50)"):
        assert shown in out
    assert "(default: None)" not in out and "(default: False)" not in out


class _ClosedPipe:
    """A stdout whose reader has gone (``inhand list | head`` after head's 10 lines)."""

    def __init__(self, lines_before_closing: int) -> None:
        self.left = lines_before_closing

    def write(self, text: str) -> int:
        self.left -= text.count("\n")
        if self.left < 0:
            raise BrokenPipeError(32, "Broken pipe")
        return len(text)

    def flush(self) -> None:
        pass


def test_a_reader_that_stops_reading_ends_the_listing_quietly(monkeypatch, capsys):
    monkeypatch.setattr("sys.stdout", _ClosedPipe(10))
    assert main(["list"]) == 141
    assert "Traceback" not in capsys.readouterr().err


def test_a_benchmark_writes_under_out_bench_not_beside_the_experiment_of_its_name(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    assert main(["bench", "haptic", "--smoke"]) == 0
    (folder,) = (tmp_path / "out" / "bench" / "haptic").iterdir()
    assert (folder / "results.json").is_file()
    assert not (tmp_path / "out" / "haptic").exists()
    assert f"output: {folder.relative_to(tmp_path)}" in capsys.readouterr().out


def test_every_option_of_every_entry_says_something_in_its_help():
    """argparse prints nothing for an option without help: each one has a text (at least its
    default), so ``inhand run NAME --help`` explains every option."""
    from inhand.cli.main import entry_parser
    from inhand.experiments.registry import BENCHMARKS, EXPERIMENTS, SWEEPS, load_builtin

    load_builtin()
    for entries in (EXPERIMENTS, BENCHMARKS, SWEEPS):
        for name, entry in entries.items():
            parser = entry_parser(entry, f"inhand {entry.kind} {name}")
            text = parser.format_help()
            for action in parser._actions:
                if action.option_strings and action.option_strings[0] != "-h":
                    assert action.help and action.help.strip(), (name, action.option_strings)
            assert "(default: None)" not in text, name
