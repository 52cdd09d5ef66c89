"""Command-line entries of the s5 haptic experiments: ``haptic-rolling``, ``haptic-dual``."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path

from tqdm import tqdm

from inhand.errors import ConfigError
from inhand.experiments.legacy import ExperimentEntry, register
from inhand.experiments.results import ExperimentResult
from inhand.experiments.table import format_table

from .config import NOISE_MODES, HapticConfig, Mode
from .outputs import write_outputs
from .run import run_trial

__all__: list[str] = []


def _arguments(mode: Mode) -> Callable[[argparse.ArgumentParser], None]:
    def add(p: argparse.ArgumentParser) -> None:
        p.add_argument("--seed", type=int, default=0, help="seed of the wrench noise")
        p.add_argument("--out", default=f"out/haptic-{mode}", help="output folder")
        p.add_argument(
            "--noise",
            default="paper",
            help="wrench noise: paper (Eq. A7 on arm 1, A8 on arm 2; default), paper-hand1, "
            "paper-hand2 (that sensor on both arms), x10 (paper with 10x the std)",
        )
        p.add_argument(
            "--slip-at",
            type=float,
            default=None,
            metavar="S",
            help="inject a slip (a tangential shove on the object) at S seconds",
        )
        p.add_argument("--squeeze", type=float, default=3.0, help="squeeze force per hand, N")
        p.add_argument(
            "--fusion",
            choices=["separate", "joint"],
            default="separate",
            help="separate: position and orientation fused apart, as s5 (default); joint: the "
            "whole 3x3 pose covariance (beyond the paper)",
        )

    return add


def _from_args(mode: Mode) -> Callable[[argparse.Namespace], HapticConfig]:
    def build(args: argparse.Namespace) -> HapticConfig:
        if args.noise not in NOISE_MODES:
            raise ConfigError(
                f"--noise {args.noise!r} unknown; use one of {', '.join(NOISE_MODES)}"
            )
        if args.seed < 0:
            raise ConfigError(f"--seed must be >= 0, got {args.seed}")
        if not (math.isfinite(args.squeeze) and 0.5 <= args.squeeze <= 20):
            raise ConfigError(f"--squeeze {args.squeeze} N not allowed; use 0.5 to 20 N")
        return HapticConfig(
            mode=mode,
            seed=args.seed,
            noise=args.noise,
            slip_at_s=args.slip_at,
            squeeze_n=args.squeeze,
            joint_fusion=args.fusion == "joint",
        )

    return build


def run_haptic(config: HapticConfig, out_dir: Path, show_progress: bool) -> ExperimentResult:
    """Run one trial into ``out_dir``, print its table, write results and plots."""
    bar = tqdm(
        total=round(config.duration_s, 2),
        unit="sim s",
        disable=not show_progress,
        leave=False,
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}]",
    )
    try:
        outcome = run_trial(config, progress=bar.update)
    finally:
        bar.close()
    artifacts = write_outputs(outcome, out_dir)
    print(
        f"{config.experiment}: noise {config.noise}, seed {config.seed}, slip at {config.slip_at_s}"
    )
    rows: list[list[object]] = []
    for k, v in outcome.result.metrics.items():
        if isinstance(v, dict):
            rows.extend([f"{k}.{kk}", vv] for kk, vv in v.items())
        else:
            rows.append([k, v])
    if rows:
        print(format_table(["metric", "value"], rows))
    reason = outcome.result.failure_reason
    print(f"status: {outcome.result.status}" + (f" ({reason})" if reason else ""))
    print(f"wrote {out_dir / 'results.json'} and {', '.join(artifacts)}")
    if outcome.error is not None:
        raise outcome.error
    return outcome.result


register(
    ExperimentEntry(
        name="haptic-rolling",
        summary="s5 Sec. 2.2: object rolled on a disc hand; orientation from the wrist wrench",
        add_arguments=_arguments("rolling"),
        from_args=_from_args("rolling"),
        run=run_haptic,
        default_config=lambda: HapticConfig(mode="rolling"),
    )
)
register(
    ExperimentEntry(
        name="haptic-dual",
        summary="s5 Sec. 5: dual-arm rolling; per-hand Algorithm 1 + Gaussian fusion vs truth",
        add_arguments=_arguments("dual"),
        from_args=_from_args("dual"),
        run=run_haptic,
        default_config=lambda: HapticConfig(mode="dual"),
    )
)
