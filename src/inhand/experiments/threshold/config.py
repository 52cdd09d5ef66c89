"""Settings of an s4 trial: which object, which force the thresholds read, the motions."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from inhand.checks import check_fields
from inhand.control.threshold_config import ThresholdConfig, ThresholdOn
from inhand.errors import ConfigError
from inhand.runtime.hosted_plant import HostedPlant
from inhand.runtime.plant_host import TRANSPORTS as RUNTIME_TRANSPORTS
from inhand.runtime.plant_host import Transport
from inhand.sim.truth import Truth

from .objects import S4Object, s4_object
from .run import TrialSettings
from .world import S4World, build_s4_world, hosted_s4_world

__all__ = ["OBJECTS", "TRANSPORTS", "ThresholdRunConfig", "hosted_threshold_plant"]

OBJECTS = ("wood-block", "paper-box", "random")
TRANSPORTS = RUNTIME_TRANSPORTS


@dataclass(frozen=True, kw_only=True)
class ThresholdRunConfig:
    """One s4 trial.

    Attributes:
        object_name: ``"wood-block"``, ``"paper-box"`` or ``"random"`` (drawn from the seed).
        seed: the object draw (``random``) and the sensors' noise.
        threshold_on: ``"total"`` (each fingertip's total normal force; default) or
            ``"element"`` (the largest element's, as s4 reads its pins).
        transport: ``"local"`` (the SimPlant in this process), ``"inproc"`` (through the
            runtime's codec and server in this process) or ``"zenoh"`` (the SimPlant in a
            second process over loopback zenoh).
        settings: the motions (lift, forward or twist, time limits).
        controller: Table 2's settings and ours (its ``threshold_on`` is set from above).
        timestep_s: physics step, s.
    """

    object_name: Literal["wood-block", "paper-box", "random"] = "wood-block"
    seed: int = 0
    threshold_on: ThresholdOn = "total"
    transport: Transport = "local"
    settings: TrialSettings = field(default_factory=TrialSettings)
    controller: ThresholdConfig = field(default_factory=ThresholdConfig)
    timestep_s: float = 0.0005

    def __post_init__(self) -> None:
        if self.object_name not in OBJECTS:
            raise ConfigError(f"object {self.object_name!r} unknown; use one of {OBJECTS}")
        if self.transport not in TRANSPORTS:
            raise ConfigError(f"transport {self.transport!r} unknown; use one of {TRANSPORTS}")
        if self.threshold_on not in ("total", "element"):
            raise ConfigError(
                f"threshold_on must be 'total' or 'element', got {self.threshold_on!r}"
            )
        check_fields(self, positive=("timestep_s",))

    def controller_config(self) -> ThresholdConfig:
        """The controller's settings with this trial's threshold reading."""
        from dataclasses import replace

        return replace(self.controller, threshold_on=self.threshold_on)

    def rngs(self) -> tuple[np.random.Generator, np.random.Generator]:
        """(object draw, sensor noise), independent streams of the seed."""
        a, b = np.random.SeedSequence(self.seed).spawn(2)
        return np.random.default_rng(a), np.random.default_rng(b)

    def object(self) -> S4Object:
        """The trial's object (the same for a given seed)."""
        return s4_object(self.object_name, self.rngs()[0])

    def world(self) -> S4World:
        """The trial's world (the same for a given config, in any process)."""
        return build_s4_world(self.object(), self.rngs()[1], timestep_s=self.timestep_s)


def hosted_threshold_plant(config: ThresholdRunConfig) -> HostedPlant[Truth]:
    """The trial's plant factory for :func:`~inhand.runtime.plant_host.open_plant_host` (a plant
    process builds the same world from ``config``)."""
    return hosted_s4_world(config.world())
