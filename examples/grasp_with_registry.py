"""A hand from the robot registry, its world, a controller run through the experiment skeleton.

    python examples/grasp_with_registry.py [--robot allegro] [--hold 1.0] [--out out/example]

The skeleton writes results.json (config, seed, metrics, criteria) into --out.
"""

import argparse
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from inhand.control.grasp_acquisition import GraspAcquisition, GraspConfig
from inhand.control.interface import ControlStatus, Status
from inhand.experiments.criteria import Criterion, at_least, at_most
from inhand.experiments.hand_world import HandWorldConfig, build_hand_world
from inhand.experiments.skeleton import Experiment, Outcome, RunContext, run_experiment
from inhand.loop.phase import run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.models.objects import get_object
from inhand.models.registry import get_hand


@dataclass(frozen=True, kw_only=True)
class HoldConfig:
    robot: str = "allegro"
    object_name: str = "cube_50"
    hold_s: float = 1.0
    seed: int = 0


class Hold(Experiment[HoldConfig]):
    name, summary = "hold-example", "close on a held-out object, let go, hold it"

    def config_from_args(self, args: argparse.Namespace) -> HoldConfig:
        return HoldConfig(robot=args.robot, hold_s=args.hold, seed=args.seed)

    def default_config(self) -> HoldConfig:
        return HoldConfig()

    def run(self, config: HoldConfig, ctx: RunContext) -> Outcome:
        robot = get_hand(config.robot)  # any registered hand
        obj = get_object(config.object_name)
        world = build_hand_world(robot, obj, HandWorldConfig(), np.random.default_rng(config.seed))
        hand, plant = world.hand, world.plant
        controller = GraspAcquisition(GraspConfig(), hand)
        q0 = plant.read().q_command
        safety = SafetyFilter(SafetyConfig(q_lower=hand.lower, q_upper=hand.upper), q0)

        def phase(duration_s: float, until: Callable[[ControlStatus], bool] | None) -> None:
            controller.reset(plant.read(), world.grasp_task())
            run_phase(
                plant, controller, safety, control_dt=0.01, duration_s=duration_s, until=until
            )

        phase(4.0, lambda s: s.code is Status.HOLDING)  # close until it holds
        p_release = plant.truth().X_PO[:3, 3].copy()  # ground truth: for the metrics only
        plant.release_object()  # the hand-over lets go
        phase(config.hold_s, None)
        truth = plant.truth()
        moved_mm = float(np.linalg.norm(truth.X_PO[:3, 3] - p_release) * 1e3)
        touching = sum(truth.finger_in_contact.values())
        metrics = {"fingers_touching": touching, "object_motion_mm": moved_mm}
        return Outcome(metrics=metrics, object=obj.describe())

    def criteria(self, config: HoldConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        return [
            at_least("fingers_touching", m["fingers_touching"], 2),
            at_most("object_motion_mm", m["object_motion_mm"], 10.0),
        ]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="allegro")
    p.add_argument("--hold", type=float, default=1.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="out/example")
    args = p.parse_args()
    experiment = Hold()
    report = run_experiment(experiment, experiment.config_from_args(args), args.out)
    print("metrics read back:", report.result.metrics, "status:", report.result.status)


if __name__ == "__main__":
    main()
