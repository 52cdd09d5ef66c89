"""The ``inhand`` command: thin parsing on top of experiments and benchmarks.

Exit status: 0 when a run completed and wrote its results (even if the trial missed its goal),
2 for bad input (the message names the bad value and what is allowed), 1 for an internal error
(after writing results.json with what it had and error.log), 130 when interrupted (Ctrl-C; the
same files written).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from inhand.errors import ConfigError, SensorError  # (MuJoCo not imported yet)

_GL_SET_BY_USER = os.environ.get("MUJOCO_GL", "")
os.environ.setdefault("MUJOCO_GL", "egl")

__all__ = ["build_parser", "entry_parser", "main"]


#: What argparse should read as a value although it starts with '-': negative numbers and
#: comma lists of numbers (``--axis -1,2,0``, ``--point -0.01,0,0.03``, ``--seed -3``).
_NUMBER = r"(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?"
_NEGATIVE_VALUE = re.compile(rf"^-{_NUMBER}(,\s*[-+]?{_NUMBER})*$")


class _Parser(argparse.ArgumentParser):
    """argparse that exits 2 with a one-line message and takes negative numbers as values."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_VALUE

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"inhand: error: {message}\n")


def _cmd_list(_: argparse.Namespace) -> int:
    from inhand.control.registry import CONTROLLERS
    from inhand.experiments.registry import BENCHMARKS, EXPERIMENTS, SWEEPS, load_builtin
    from inhand.models.objects import CATALOG
    from inhand.models.registry import ROBOTS

    load_builtin()
    sections = {
        "experiments (inhand run NAME):": {n: e.summary for n, e in EXPERIMENTS.items()},
        "sweeps (inhand sweep NAME --param SETTING=V1,V2,...):": {
            n: e.summary for n, e in SWEEPS.items()
        },
        "benchmarks (inhand bench NAME):": {n: e.summary for n, e in BENCHMARKS.items()},
        "robots:": {n: f"{r.dof:>2} DOF  {r.summary}" for n, r in ROBOTS.items()},
        "controllers:": {
            n: f"{c.summary} (inhand run {c.experiment})" for n, c in CONTROLLERS.items()
        },
    }
    for title, rows in sections.items():
        print(title)
        width = max(16, *(len(n) + 1 for n in rows))
        for name, text in sorted(rows.items()):
            print(f"  {name:<{width}} {text}")
    print("sensors:")
    print("  fingertip-force  3-axis fingertip force (s1), contact point from its direction")
    print("  tactile-array    16 x 16 taxels at 5 mm (s2) on pads or domes, from MuJoCo depths")
    print("  optical-dome     41-element optical 3-axis dome (s4), grey value + centroid shift")
    print("  fiducial-camera  rendered AprilTag 36h11 camera at 30 Hz (s2, s3); fast noisy twin")
    print("  wrist-ft         6-axis wrist force/torque with the s5 covariances, gain and bias")
    print("objects (--object NAME, or 'random' with --seed N):")
    for name, obj in sorted(CATALOG.items()):
        d = obj.describe()
        print(f"  {name:<16} {d['shape']:<9} {obj.mass * 1e3:7.1f} g  mu {obj.friction:.2f}")
    return 0


def _no_default(action: argparse.Action) -> bool:
    """An option whose default says nothing (None, a flag's False, suppressed)."""
    return any(action.default is v for v in (None, False, argparse.SUPPRESS))


class _DefaultsFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows ``(default: X)`` where an option has a real default its help does not state."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if _no_default(action) or "default" in text.lower():
            return text
        return super()._get_help_string(action)


def _show_defaults(parser: argparse.ArgumentParser) -> None:
    """Give every option with a default and no help text one that shows the default (argparse
    prints nothing for an option whose help is empty)."""
    for action in parser._actions:
        if action.help is None and not _no_default(action):
            action.help = "(default: %(default)s)"


def _out_root(entry: Any) -> str:
    """Where an entry's fresh run folders go: ``out``, ``out/bench`` for a benchmark (so that
    ``inhand bench reorient`` and ``inhand run reorient`` do not share ``out/reorient``)."""
    return "out/bench" if entry.kind == "benchmark" else "out"


def _parse_entry(entry: Any, prog: str, rest: Sequence[str]) -> tuple[Any, argparse.Namespace]:
    """The entry's config from its options, with the skeleton's ``--seed`` and ``--out``."""
    opts = entry_parser(entry, prog).parse_args(list(rest))
    if opts.smoke:
        return entry.fast_config(), opts
    return entry.config_from_args(opts), opts


def entry_parser(entry: Any, prog: str) -> argparse.ArgumentParser:
    """The parser of ``inhand run|bench|sweep NAME``: the skeleton's options and the entry's."""
    sub = _Parser(
        prog=prog,
        description=entry.summary,
        formatter_class=_DefaultsFormatter,
    )
    sub.add_argument("--seed", type=int, default=0, help="seed of every random draw (>= 0)")
    sub.add_argument(
        "--out",
        default=None,
        help=f"output folder: new, empty, or an earlier run's (cleared); by default a fresh "
        f"{_out_root(entry)}/{entry.name}/<YYYYmmdd-HHMMSS>",
    )
    sub.add_argument(
        "--smoke",
        action="store_true",
        help="a short setting that checks the installation (other options are ignored)",
    )
    if entry.kind == "benchmark":
        sub.add_argument("--json", default=None, help="also write the figures to this JSON file")
    else:
        sub.add_argument(
            "--viewer",
            action="store_true",
            help="show the simulated world in MuJoCo's interactive viewer as it runs, throttled "
            "to real time (needs a display; without one the run goes on and says so)",
        )
    entry.add_arguments(sub)
    _show_defaults(sub)
    return sub


def _run_entry(entry: Any, prog: str, rest: Sequence[str]) -> tuple[int, Any, argparse.Namespace]:
    from inhand.experiments.skeleton import run_experiment

    config, opts = _parse_entry(entry, prog, rest)
    viewer = None
    if getattr(opts, "viewer", False):
        from inhand.viz.viewer import LiveViewer

        viewer = LiveViewer()
    report = run_experiment(
        entry,
        config,
        opts.out,
        show_progress=sys.stderr.isatty(),
        command=["inhand", *prog.split()[1:], *rest],
        out_root=_out_root(entry),
        viewer=viewer,
    )
    if report.result.status == "interrupted":
        print(f"inhand: interrupted; partial results in {report.out_dir}", file=sys.stderr)
    return report.exit_code, report, opts


def _entries_help(kind: str) -> int:
    """``inhand run --help`` / ``bench --help`` / ``sweep --help``: usage and the names, exit 0."""
    from inhand.experiments.registry import BENCHMARKS, EXPERIMENTS, SWEEPS, load_builtin

    load_builtin()
    entries = {"run": EXPERIMENTS, "bench": BENCHMARKS, "sweep": SWEEPS}[kind]
    what = {"run": "experiment", "bench": "benchmark", "sweep": "sweep"}[kind]
    print(f"usage: inhand {kind} NAME [options]   (inhand {kind} NAME --help: its options)")
    print(f"{what}s:")
    width = max(16, *(len(n) + 1 for n in entries))
    for name, entry in sorted(entries.items()):
        print(f"  {name:<{width}} {entry.summary}")
    return 0


def _cmd_runs(args: argparse.Namespace) -> int:
    from inhand.cli.runs import print_runs

    return print_runs(Path(args.dir))


def _cmd_run(args: argparse.Namespace) -> int:
    from inhand.experiments.registry import get_experiment

    entry = get_experiment(args.name)
    return _run_entry(entry, f"inhand run {args.name}", args.rest)[0]


def _cmd_sweep(args: argparse.Namespace) -> int:
    from inhand.experiments.registry import get_sweep

    entry = get_sweep(args.name)
    return _run_entry(entry, f"inhand sweep {args.name}", args.rest)[0]


def _cmd_bench(args: argparse.Namespace) -> int:
    import json

    from inhand.experiments.registry import get_benchmark
    from inhand.experiments.results import write_atomic

    entry = get_benchmark(args.name)
    code, report, opts = _run_entry(entry, f"inhand bench {args.name}", args.rest)
    json_path = opts.json or args.json  # before or after the name
    if json_path:  # the figures alone, as earlier versions wrote them
        path = Path(json_path)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, json.dumps(report.result.to_dict()["metrics"], indent=2) + "\n")
        print(f"wrote {path}")
    return int(code)


def _cmd_up(args: argparse.Namespace) -> int:
    from inhand.experiments.skeleton import run_experiment
    from inhand.experiments.threshold.up_experiment import ThresholdUp

    entry = ThresholdUp()
    report = run_experiment(
        entry,
        entry.config_from_args(args),
        args.out,
        command=["inhand", *args.argv],
    )
    if report.result.status == "interrupted":
        print(f"inhand: interrupted; partial results in {report.out_dir}", file=sys.stderr)
    return report.exit_code


def _cmd_schema(_: argparse.Namespace) -> int:
    from inhand.experiments.schema import schema_text

    sys.stdout.write(schema_text())
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser."""
    parser = _Parser(
        prog="inhand", description="Touch-driven in-hand manipulation of unknown objects."
    )
    subs = parser.add_subparsers(dest="command", required=True)
    subs.add_parser("list", help="experiments, benchmarks, robots, sensors and objects")
    subs.add_parser("schema", help="print the JSON schema of results.json")
    runs = subs.add_parser("runs", help="past runs under a folder: status, start, headline")
    runs.add_argument("dir", nargs="?", default="out", help="folder to search (default: out)")
    run = subs.add_parser(
        "run", help="run an experiment (inhand run NAME --help for its options)", add_help=False
    )
    run.add_argument("name", help="experiment name (see inhand list)")
    run.add_argument("rest", nargs=argparse.REMAINDER)
    bench = subs.add_parser(
        "bench",
        help="benchmarks: ratios measured side by side in one run (inhand list names them)",
        add_help=False,
    )
    bench.add_argument("name", help="benchmark name (see inhand list)")
    bench.add_argument("--json", default=None, help="also write the figures to this JSON file")
    bench.add_argument("rest", nargs=argparse.REMAINDER)
    sweep = subs.add_parser(
        "sweep",
        help="trials over a grid of settings (inhand sweep NAME --help for its options)",
        add_help=False,
    )
    sweep.add_argument("name", help="what to sweep (see inhand list)")
    sweep.add_argument("rest", nargs=argparse.REMAINDER)
    up = subs.add_parser(
        "up",
        help="start a method's controllers as separate processes beside the simulated plant",
        formatter_class=_DefaultsFormatter,
    )
    up.add_argument("method", choices=("threshold",), help="the method (s4: threshold)")
    up.add_argument(
        "--object",
        choices=("wood-block", "paper-box", "random"),
        default="wood-block",
        help="the s4 object (random: a box of stated stiffness drawn from --seed)",
    )
    up.add_argument("--seed", type=int, default=0, help="seed of every random draw (>= 0)")
    up.add_argument(
        "--threshold-on",
        choices=("total", "element"),
        default="total",
        help="STOP / EVADE on each fingertip's total force or on s4's per-element F1 / F2",
    )
    up.add_argument(
        "--bus",
        choices=("zenoh", "inproc"),
        default="zenoh",
        help="zenoh: one process per node on loopback (default); inproc: threads",
    )
    up.add_argument("--duration", type=float, default=30.0, help="simulated time limit, s")
    up.add_argument(
        "--out",
        default=None,
        help="output folder: new, empty, or an earlier run's (cleared); by default a fresh "
        "out/up-threshold/<YYYYmmdd-HHMMSS>",
    )
    up.add_argument(
        "--network", default=None, help="network file: allowed peers, TLS (docs/runtime.md)"
    )
    _show_defaults(up)
    return parser


def _viewer_gl(argv: Sequence[str]) -> None:
    """With ``--viewer`` and a display, offscreen rendering (cameras, ``--video``) goes through
    GLFW like the viewer's window: an EGL context beside the window's GLX one ends the process
    (an X error or a libglvnd assertion, measured under Xvfb). A ``MUJOCO_GL`` the user set is
    kept (with a line saying what to do if the run then crashes), and so is a backend already
    loaded (MuJoCo reads ``MUJOCO_GL`` when imported)."""
    if "--viewer" not in argv or not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        return
    if _GL_SET_BY_USER:
        if _GL_SET_BY_USER != "glfw":
            print(
                f"viewer: MUJOCO_GL={_GL_SET_BY_USER} is set; if the run renders offscreen and "
                "crashes beside the window, unset it (or set MUJOCO_GL=glfw)"
            )
        return
    if "mujoco" not in sys.modules:
        os.environ["MUJOCO_GL"] = "glfw"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``inhand`` command."""
    argv = list(sys.argv[1:] if argv is None else argv)
    _viewer_gl(argv)
    if argv[:1] in (["run"], ["bench"], ["sweep"]) and (
        len(argv) == 1 or argv[1] in ("-h", "--help")
    ):
        return _entries_help(argv[0])
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = argv
    commands = {
        "runs": _cmd_runs,
        "list": _cmd_list,
        "run": _cmd_run,
        "bench": _cmd_bench,
        "sweep": _cmd_sweep,
        "schema": _cmd_schema,
        "up": _cmd_up,
    }
    try:
        return commands[args.command](args)
    except (ConfigError, SensorError) as exc:  # bad input: the message names the value
        print(f"inhand: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("inhand: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # ``inhand list | head``: the reader stopped reading
        _silence_stdout()
        return 141  # 128 + SIGPIPE, as a tool killed by the broken pipe reports


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the exit's flush does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real file behind stdout (a test's)
        pass


if __name__ == "__main__":
    sys.exit(main())
