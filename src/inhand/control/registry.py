"""The registered controllers: name -> controller class, with the experiment that exercises it.

Every controller here is held to the honesty rule by tests/test_honesty.py: it is recorded in a
real trial of ``experiment`` (run short, through the skeleton) and replayed where the simulator
cannot be imported. A new controller is one module and one entry here.
"""

from __future__ import annotations

from dataclasses import dataclass

from inhand.control.circular_reorientation import CircularReorientation
from inhand.control.dual_arm_rolling import DualArmRolling
from inhand.control.grasp_acquisition import GraspAcquisition
from inhand.control.rigid_tips import RigidTipPath
from inhand.control.rigidity import RigidityController
from inhand.control.threshold import ThresholdController
from inhand.control.visuotactile import VisuotactileController

__all__ = ["CONTROLLERS", "ControllerEntry"]


@dataclass(frozen=True)
class ControllerEntry:
    """One controller.

    Attributes:
        name: the controller's name.
        cls: the class (constructed from its config and its robot's kinematics).
        summary: one line: the method and its paper.
        experiment: a registered experiment whose short setting runs this controller.
    """

    name: str
    cls: type
    summary: str
    experiment: str


CONTROLLERS: dict[str, ControllerEntry] = {
    e.name: e
    for e in (
        ControllerEntry(
            "grasp-acquisition",
            GraspAcquisition,
            "close every finger until touch, then hold the s1 force law",
            "grasp",
        ),
        ControllerEntry(
            "circular-reorientation",
            CircularReorientation,
            "s1: circular fingertip paths about (u, c), force adjustment, finger IK",
            "reorient",
        ),
        ControllerEntry(
            "dual-arm-rolling",
            DualArmRolling,
            "s5: squeeze and roll an object between two disc hands from encoders",
            "haptic-dual",
        ),
        ControllerEntry(
            "rigidity",
            RigidityController,
            "s3: graph-rigidity force planning, penetration targets, no touch (LEAP-like hand)",
            "rigidity-cup",
        ),
        ControllerEntry(
            "rigid-tips",
            RigidTipPath,
            "s3 yarn: the fingertips moved as one rigid body in free space (TRD)",
            "rigidity-yarn",
        ),
        ControllerEntry(
            "threshold",
            ThresholdController,
            "s4: STOP / EVADE thresholds, slip re-push and hardness from the first touch, domes",
            "threshold",
        ),
        ControllerEntry(
            "visuotactile",
            VisuotactileController,
            "s2: composite position/force control of an object between tactile pads, vision",
            "visuotactile",
        ),
    )
}
"""The registered controllers."""
