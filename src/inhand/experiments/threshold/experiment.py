"""``threshold``: s4's object manipulation (Sec. VI) on the skeleton.

The fingers close along x_B until STOP, feel the object's hardness on the first touch and choose
the grip from it, the hand-over lets go, the arm lifts the object along y_B and then moves it
forward along z_B (a hard object) or the fingertips twist it about z_B (a soft one). Criteria
(issue 11): never crushed, never dropped, hardness classified correctly, the motion completed.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar

from inhand.experiments.criteria import Criterion, is_true
from inhand.experiments.registry import register
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.experiments.values import save_rows
from inhand.runtime.plant_host import open_plant_host
from inhand.viz.threshold import plot_threshold

from .config import OBJECTS, TRANSPORTS, ThresholdRunConfig, hosted_threshold_plant
from .metrics import METRIC_MEANINGS, trial_metrics
from .run import ThresholdTrial, TrialSettings, run_threshold_trial
from .world import hosted_s4_world

__all__ = ["ThresholdExperiment", "run_configured_trial"]


def run_configured_trial(
    config: ThresholdRunConfig, *, progress: Callable[[float], None] | None = None
) -> tuple[ThresholdTrial, dict[str, Any]]:
    """One trial of ``config`` with its plant over ``config.transport``; the trial and its
    metrics (the link's latency included when the plant is behind a transport)."""
    world = config.world()
    built = hosted_s4_world(world)
    with open_plant_host(config.transport, hosted_threshold_plant, config, built=built) as host:
        trial = run_threshold_trial(
            world,
            config.controller_config(),
            config.settings,
            plant=host.plant,
            release=lambda: host.action("release_object"),
            truth=host.truth,
            progress=progress,
        )
        link = host.link_metrics()
    metrics = trial_metrics(trial, world.obj)
    metrics["threshold_on"] = config.threshold_on
    metrics["transport"] = config.transport
    metrics.update(link)
    return trial, metrics


class ThresholdExperiment(Experiment[ThresholdRunConfig]):
    """s4 Sec. VI: the wood block and the paper box (or a random object of stated stiffness)."""

    name = "threshold"
    summary = "s4: two dome fingers on a 3-DOF arm grasp, lift and move or twist an object"
    metric_descriptions: ClassVar[Mapping[str, str]] = METRIC_MEANINGS

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--object",
            dest="object_name",
            choices=OBJECTS,
            default="wood-block",
            help="the s4 object (random: a box of stated stiffness drawn from --seed)",
        )
        p.add_argument(
            "--threshold-on",
            choices=("total", "element"),
            default="total",
            help="the force F1 / F2 apply to: each fingertip's total (default) or the largest "
            "element's (s4's pins)",
        )
        p.add_argument(
            "--transport",
            choices=TRANSPORTS,
            default="local",
            help="where the plant runs: this process (default), behind the runtime's codec in "
            "this process (inproc), or a second process over zenoh on loopback",
        )

    def config_from_args(self, args: argparse.Namespace) -> ThresholdRunConfig:
        return ThresholdRunConfig(
            object_name=args.object_name,
            seed=args.seed,
            threshold_on=args.threshold_on,
            transport=args.transport,
        )

    def default_config(self) -> ThresholdRunConfig:
        return ThresholdRunConfig()

    def fast_config(self) -> ThresholdRunConfig:
        return ThresholdRunConfig(
            settings=TrialSettings(lift_m=0.005, forward_m=0.005, twist_deg=5.0, hold_s=0.1)
        )

    def run(self, config: ThresholdRunConfig, ctx: RunContext) -> Outcome:
        s = config.settings
        progress = ctx.progress(round(s.grasp_timeout_s + 6.0, 1), "sim s")
        trial, metrics = run_configured_trial(config, progress=progress)
        return Outcome(
            metrics=metrics,
            failure_reason=trial.failure,
            object=config.object().describe(),
            data=trial,
        )

    def criteria(self, config: ThresholdRunConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        return [
            is_true("not crushed", not m["crushed"], "issue 11: the paper box is never crushed"),
            is_true("not dropped", not m["dropped"], "issue 11: the wood block is never dropped"),
            is_true("hardness correct", m["hardness_correct"], "issue 11: in every trial"),
            is_true("motion completed", m["completed"], "grasped, lifted, moved or twisted"),
        ]

    def plots(self, config: ThresholdRunConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        trial = outcome.data
        if not isinstance(trial, ThresholdTrial) or not len(trial.rows):
            return []
        files = save_rows(trial.rows, out_dir)
        c = config.controller_config()
        plot_threshold(
            trial,
            out_dir / "threshold.png",
            title=self.headline(config),
            stop_n=c.stop_n,
            evade_n=c.evade_n,
            crush_n=outcome.object.get("crush_force") if isinstance(outcome.object, dict) else None,
            dr_m=c.centroid_change_m,
        )
        return [*files, "threshold.png"]

    def headline(self, config: ThresholdRunConfig) -> str:
        return (
            f"threshold: {config.object_name}, thresholds on the {config.threshold_on} force, "
            f"transport {config.transport}, seed {config.seed}"
        )


register(ThresholdExperiment())
