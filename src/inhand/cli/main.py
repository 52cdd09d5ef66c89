"""The ``inhand`` command: thin parsing on top of experiments and benchmarks.

Exit status: 0 when a run completed and wrote its results (even if the trial missed its goal),
2 for bad input (the message names the bad value and what is allowed), 1 for an internal error
(after writing what it had).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from inhand.errors import ConfigError, SensorError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse that exits 2 with a one-line message (its default status for usage errors)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"inhand: error: {message}\n")


def _cmd_list(_: argparse.Namespace) -> int:
    from inhand.experiments.registry import REGISTRY, _load_builtin
    from inhand.models.objects import CATALOG
    from inhand.models.registry import ROBOTS

    _load_builtin()
    print("experiments:")
    for name, entry in sorted(REGISTRY.items()):
        print(f"  {name:<16} {entry.summary}")
    print("robots:")
    for name, robot in sorted(ROBOTS.items()):
        print(f"  {name:<16} {robot.dof:>2} DOF  {robot.summary}")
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


def _cmd_run(args: argparse.Namespace) -> int:
    from inhand.experiments.registry import get_experiment
    from inhand.experiments.results import ExperimentResult, ensure_out_dir

    entry = get_experiment(args.name)
    sub = _Parser(prog=f"inhand run {args.name}", description=entry.summary)
    entry.add_arguments(sub)
    opts = sub.parse_args(args.rest)
    config = entry.from_args(opts)
    out_dir = ensure_out_dir(opts.out)
    try:
        entry.run(config, out_dir, sys.stderr.isatty())
    except (ConfigError, SensorError):
        raise
    except Exception as exc:  # an internal error: keep what we know, then exit 1
        log = out_dir / "error.log"
        log.write_text(traceback.format_exc())
        if not (out_dir / "results.json").exists():
            ExperimentResult(
                experiment=args.name,
                status="failed",
                failure_reason=f"internal error: {type(exc).__name__}: {exc}",
                seed=getattr(config, "seed", 0),
                config=config,
            ).write(out_dir)
        print(f"inhand: internal error: {exc} (traceback in {log})", file=sys.stderr)
        return 1
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from inhand.experiments.bench import run_bench

    return run_bench(args.name, json_path=Path(args.json) if args.json else None)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser."""
    from inhand.experiments.registry import BENCHMARKS

    parser = _Parser(
        prog="inhand", description="Touch-driven in-hand manipulation of unknown objects."
    )
    subs = parser.add_subparsers(dest="command", required=True)
    subs.add_parser("list", help="experiments, robots, sensors and objects")
    run = subs.add_parser(
        "run", help="run an experiment (inhand run NAME --help for its options)", add_help=False
    )
    run.add_argument("name", help="experiment name (see inhand list)")
    run.add_argument("rest", nargs=argparse.REMAINDER)
    bench = subs.add_parser("bench", help="benchmarks: ratios measured side by side in one run")
    bench.add_argument("name", help="what to benchmark: " + ", ".join(sorted(BENCHMARKS)))
    bench.add_argument("--json", default=None, help="also write the figures to this JSON file")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``inhand`` command."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "list":
            return _cmd_list(args)
        if args.command == "run":
            return _cmd_run(args)
        return _cmd_bench(args)
    except (ConfigError, SensorError) as exc:  # bad input: the message names the value
        print(f"inhand: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
