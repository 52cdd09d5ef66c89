"""What an experiment hosts and what it gets back: a plant with its truth, behind one interface.

A plant factory builds a :class:`HostedPlant`: the plant the controller drives, the scenario
actions a server may run on it (a hand-over letting go), and a ``truth`` function for the
experiment's metrics. A :class:`PlantHost` hands the controller only :attr:`PlantHost.plant`
(the Plant protocol); truth, actions and the link's timing are the experiment driver's, through
the host itself, never through the plant object or its channel.
"""

from __future__ import annotations

import abc
import math
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import TracebackType
from typing import Any, Generic, TypeVar

from inhand.control.interface import Command, Observation
from inhand.control.plant import Plant
from inhand.errors import ConfigError
from inhand.runtime.link_timing import LinkStats
from inhand.runtime.plant_server import PlantServerConfig

__all__ = ["HostConfig", "HostedPlant", "LockedPlant", "PlantFactory", "PlantHost"]

TruthT = TypeVar("TruthT")
ConfigT = TypeVar("ConfigT")


@dataclass(frozen=True, kw_only=True)
class HostedPlant(Generic[TruthT]):
    """A plant as a factory builds it.

    Attributes:
        plant: the plant a controller will drive.
        truth: ground truth now (read by the experiment's metrics only); over a process it
            must be picklable.
        actions: scenario actions by name (e.g. ``"release_object"``); empty for real plants.
    """

    plant: Plant
    truth: Callable[[], TruthT]
    actions: Mapping[str, Callable[[], None]] = field(default_factory=dict)


PlantFactory = Callable[[ConfigT], HostedPlant[TruthT]]
"""Builds the hosted plant from a config (which carries the seed), deterministically. For the
``zenoh`` transport it runs in a spawned process: a module-level function with a picklable
config, so the parent can build the same world from the same config when it needs it."""


@dataclass(frozen=True, kw_only=True)
class HostConfig:
    """How a hosted plant's server and link behave.

    Attributes:
        server: the plant server's watchdog and polling (the watchdog holds the plant when the
            experiment goes quiet, e.g. while it scores after the last tick).
        reply_timeout_s: longest wait for one reply, s.
        start_timeout_s: longest wait for a plant process to build its plant and serve, s.
        stop_timeout_s: longest wait for a plant process to stop before it is terminated, s.
    """

    server: PlantServerConfig = field(
        default_factory=lambda: PlantServerConfig(watchdog_timeout_s=2.0)
    )
    reply_timeout_s: float = 10.0
    start_timeout_s: float = 120.0
    stop_timeout_s: float = 10.0

    def __post_init__(self) -> None:
        for name in ("reply_timeout_s", "start_timeout_s", "stop_timeout_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"{name} must be a finite number > 0 s, got {v!r}")


class LockedPlant:
    """A plant whose every call, its truth and its actions take one lock (a server thread and
    the experiment's truth reads never interleave inside the simulator)."""

    def __init__(self, hosted: HostedPlant[Any]) -> None:
        self._hosted = hosted
        self._lock = threading.Lock()

    @property
    def time(self) -> float:
        with self._lock:
            return self._hosted.plant.time

    @property
    def dt(self) -> float:
        with self._lock:
            return self._hosted.plant.dt

    def read(self) -> Observation:
        with self._lock:
            return self._hosted.plant.read()

    def write(self, command: Command) -> None:
        with self._lock:
            self._hosted.plant.write(command)

    def step(self, n_steps: int = 1) -> None:
        with self._lock:
            self._hosted.plant.step(n_steps)

    def truth(self) -> Any:
        """The hosted plant's truth, under the lock."""
        with self._lock:
            return self._hosted.truth()

    def actions(self) -> dict[str, Callable[[], None]]:
        """The hosted plant's actions, each under the lock."""
        return {name: self._locked(a) for name, a in self._hosted.actions.items()}

    def _locked(self, action: Callable[[], None]) -> Callable[[], None]:
        def run() -> None:
            with self._lock:
                action()

        return run


class PlantHost(abc.ABC, Generic[TruthT]):
    """A plant hosted for an experiment: :attr:`plant` for the controller, the rest for the
    driver. A context manager: leaving it closes the host (stops a server, ends a plant
    process), however the block ends."""

    transport: str

    @property
    @abc.abstractmethod
    def plant(self) -> Plant:
        """The plant to hand to the controller and the loop (the Plant protocol only)."""

    @abc.abstractmethod
    def truth(self) -> TruthT:
        """Ground truth now, for metrics (never give it, or this host, to a controller)."""

    @abc.abstractmethod
    def action(self, name: str) -> None:
        """Run the named scenario action (TransportError / ConfigError for an unknown one)."""

    def link_stats(self) -> LinkStats | None:
        """The link's timing so far (after :meth:`close`: the whole run); None for a plant in
        this process without a link."""
        return None

    def link_metrics(self) -> dict[str, float | int | str]:
        """:meth:`LinkStats.metrics` of the link, or {} without one (``local``)."""
        stats = self.link_stats()
        return {} if stats is None else stats.metrics()

    def close(self) -> None:
        """Release the host; idempotent."""

    def __enter__(self) -> PlantHost[TruthT]:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
